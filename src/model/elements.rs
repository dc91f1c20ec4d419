//! The driveline's elements as the parameters describe them, in chain order
//! (the table in [`layout`](super::layout)), and what the composition and the
//! linear model read off all of them alike.

use super::clutch::ClutchDamper;
use super::lash::Lash;
use super::layout::{Arms, CLUTCH, LASH_ELEMENTS, N_ELEMENTS, N_LASHES, N_SHAFTS, SHAFT_ELEMENTS};
use super::params::Params;
use super::shaft::Shaft;

#[derive(Clone, Debug, PartialEq)]
pub struct Elements {
    pub clutch: ClutchDamper,
    /// Input spline, 3rd gear, final drive, drive shaft (see `layout::LASH_NAMES`).
    pub lashes: [Lash; N_LASHES],
    /// The output shaft (see `layout::SHAFT_ELEMENTS`).
    pub shafts: [Shaft; N_SHAFTS],
}

impl Elements {
    /// The elements without element dampers.
    pub fn new(p: &Params) -> Self {
        Elements {
            clutch: ClutchDamper {
                k11: p.clutch_k11,
                k21: p.clutch_k21,
                k12: p.clutch_k12,
                k22: p.clutch_k22,
                phi11: p.clutch_phi11,
                phi12: p.clutch_phi12,
                h1: p.clutch_h1,
                h2: p.clutch_h2,
                damping: 0.0,
            },
            lashes: [
                Lash::spline(p.input_spline_stiffness, p.input_spline_lash),
                Lash::gear_pair(p.gear3_stiffness, p.gear3_backlash, p.gear3_radius_input, p.gear3_radius_output),
                Lash::gear_pair(
                    p.final_drive_stiffness,
                    p.final_drive_backlash,
                    p.final_drive_radius_pinion,
                    p.final_drive_radius_wheel,
                ),
                Lash::spline(p.drive_shaft_stiffness, p.drive_shaft_lash),
            ],
            shafts: [Shaft::new(p.output_shaft_stiffness)],
        }
    }

    /// Size of each element's deflection under 100 N·m of engine torque, plus
    /// its lash or first clutch stage: what the relative tolerance applies to.
    pub fn deflection_scales(p: &Params) -> [f64; N_ELEMENTS] {
        let ag = p.ratio_gear3();
        let agd = ag * p.ratio_final_drive();
        let t = 100.0;
        [
            t / p.clutch_k21 + p.clutch_phi11,
            t / p.input_spline_stiffness + p.input_spline_lash,
            t / p.gear3_radius_input / p.gear3_stiffness + p.gear3_backlash,
            t * ag / p.output_shaft_stiffness,
            t * ag / p.final_drive_radius_pinion / p.final_drive_stiffness + p.final_drive_backlash,
            t * agd / p.drive_shaft_stiffness + p.drive_shaft_lash,
        ]
    }

    /// A value per element, in element order: `clutch` for the clutch, and
    /// what `shaft` and `lash` give for each shaft and lash.
    fn table<T: Copy>(&self, clutch: T, shaft: impl Fn(&Shaft) -> T, lash: impl Fn(&Lash) -> T) -> [T; N_ELEMENTS] {
        let mut out = [clutch; N_ELEMENTS];
        for (s, &e) in SHAFT_ELEMENTS.iter().enumerate() {
            out[e] = shaft(&self.shafts[s]);
        }
        for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
            out[e] = lash(&self.lashes[l]);
        }
        out
    }

    /// Each element's kinematics.
    pub fn arms(&self) -> [Arms; N_ELEMENTS] {
        self.table(ClutchDamper::ARMS, |_| Shaft::ARMS, |l| l.arms)
    }

    /// Each element's stiffness in the linearised model: contacts closed, the
    /// clutch in its positive 2nd stage.
    pub fn linear_stiffness(&self) -> [f64; N_ELEMENTS] {
        self.table(self.clutch.k21, |s| s.stiffness, |l| l.stiffness)
    }

    /// Sets each element's damper coefficient.
    pub fn set_damping(&mut self, c: [f64; N_ELEMENTS]) {
        self.clutch.damping = c[CLUTCH];
        for (s, &e) in SHAFT_ELEMENTS.iter().enumerate() {
            self.shafts[s].damping = c[e];
        }
        for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
            self.lashes[l].damping = c[e];
        }
    }

    /// Element `e`'s elastic law in the smoothed model.
    pub fn elastic_smoothed(&self, e: usize, d: f64, sigma: f64) -> f64 {
        if let Some(s) = SHAFT_ELEMENTS.iter().position(|&x| x == e) {
            self.shafts[s].elastic(d)
        } else if let Some(l) = LASH_ELEMENTS.iter().position(|&x| x == e) {
            self.lashes[l].elastic_smoothed(d, sigma)
        } else {
            self.clutch.elastic_smoothed(d, sigma)
        }
    }

    /// Deflection of each element carrying `loads` at rest under the exact laws
    /// (lashes closed on the loaded flank).
    pub fn displacements_for(&self, loads: &[f64; N_ELEMENTS]) -> [f64; N_ELEMENTS] {
        let mut d = [self.clutch.deflection_for(loads[CLUTCH]); N_ELEMENTS];
        for (s, &e) in SHAFT_ELEMENTS.iter().enumerate() {
            d[e] = self.shafts[s].displacement_for(loads[e]);
        }
        for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
            d[e] = self.lashes[l].displacement_for(loads[e]);
        }
        d
    }

    /// Elastic energy of the exact laws at deflections `d` [J].
    pub fn elastic_energy(&self, d: &[f64]) -> f64 {
        self.clutch.elastic_energy(d[CLUTCH])
            + SHAFT_ELEMENTS.iter().enumerate().map(|(s, &e)| self.shafts[s].energy(d[e])).sum::<f64>()
            + LASH_ELEMENTS.iter().enumerate().map(|(l, &e)| self.lashes[l].energy(d[e])).sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::layout::{ELEMENTS, FINAL_DRIVE, GEAR3, LASH_ELEMENTS, OUTPUT_SHAFT};

    #[test]
    fn the_parameters_land_in_their_elements() {
        let p = Params::default();
        let el = Elements::new(&p);
        let arms = el.arms();
        assert_eq!(arms[LASH_ELEMENTS[GEAR3]], Arms { driving: p.gear3_radius_input, driven: p.gear3_radius_output });
        assert_eq!(
            arms[LASH_ELEMENTS[FINAL_DRIVE]],
            Arms { driving: p.final_drive_radius_pinion, driven: p.final_drive_radius_wheel }
        );
        for (e, joint) in ELEMENTS.iter().enumerate() {
            assert_eq!(joint.mesh, arms[e] != Arms::COAXIAL, "element {e}");
        }
        assert_eq!(
            el.linear_stiffness(),
            [
                p.clutch_k21,
                p.input_spline_stiffness,
                p.gear3_stiffness,
                p.output_shaft_stiffness,
                p.final_drive_stiffness,
                p.drive_shaft_stiffness,
            ]
        );
        // Rigid motion at the speed ratios deforms no element.
        let n = p.rigid_speed_ratios();
        for (e, j) in ELEMENTS.iter().enumerate() {
            assert!(arms[e].rate(n[j.driving], n[j.driven]).abs() < 1e-15, "element {e}");
        }
    }

    #[test]
    fn damping_and_rest_deflections_reach_every_element() {
        let mut el = Elements::new(&Params::default());
        el.set_damping([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(el.clutch.damping, 1.0);
        assert_eq!(el.shafts.map(|s| s.damping), [4.0]);
        assert_eq!(el.lashes.map(|l| l.damping), [2.0, 3.0, 5.0, 6.0]);
        let loads = [30.0, 29.0, 800.0, 35.0, -1100.0, -130.0];
        let d = el.displacements_for(&loads);
        for (e, (&load, &d)) in loads.iter().zip(&d).enumerate() {
            // The smoothed law at sigma = 1e9 is within k b /(pi sigma) of the exact one.
            let back = el.elastic_smoothed(e, d, 1e9);
            assert!((back - load).abs() < 1e-6 * load.abs(), "element {e}: {back} vs {load}");
        }
    }

    #[test]
    fn the_energy_is_the_elements_own() {
        let el = Elements::new(&Params::default());
        let d = [0.1, 3e-3, 5e-5, 1e-3, -7e-5, -0.01];
        let own = el.clutch.elastic_energy(d[0])
            + el.shafts[0].energy(d[OUTPUT_SHAFT])
            + LASH_ELEMENTS.iter().enumerate().map(|(l, &e)| el.lashes[l].energy(d[e])).sum::<f64>();
        assert_eq!(el.elastic_energy(&d), own);
        assert!(own > 0.0);
    }
}
