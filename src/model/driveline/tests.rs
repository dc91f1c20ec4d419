//! The composition: element loads reach the bodies as the kinematics say,
//! the reported loads are the ones that drive the bodies, the quasi-static
//! start is at rest relative to the rigid motion, and every state's modes
//! agree with its switching functions.

use super::*;
use crate::model::layout::N_ELEMENTS;

/// A deterministic spread of numbers in [-1, 1).
struct Spread(u64);

impl Spread {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// States around the quasi-static one under 30 N·m: each deflection within
/// three of its error scales (through the lashes' clearances), speeds within
/// 20 rad/s; every fourth state moved only slightly beyond the input shaft,
/// where the clutch sticks.
fn states(d: &Driveline, n: usize) -> Vec<[f64; N_STATES]> {
    let inputs = Inputs::constant(30.0, 0.0);
    let y0 = d.quasi_static_state(260.0, 0.0, &inputs);
    let mut r = Spread(7);
    (0..n)
        .map(|k| {
            let mut y = y0;
            if k % 4 == 0 {
                for (e, x) in y[..SPEED].iter_mut().enumerate().skip(2) {
                    *x += 0.01 * d.error_scale(e) * r.next();
                }
                return y;
            }
            for (e, x) in y[..SPEED].iter_mut().enumerate() {
                *x += 3.0 * d.error_scale(e) * r.next();
            }
            for w in &mut y[SPEED..] {
                *w += 20.0 * r.next();
            }
            y
        })
        .collect()
}

fn settings() -> Vec<Params> {
    let mut all = Vec::new();
    for contact_model in [ContactModel::Exact, ContactModel::Smoothed] {
        for damping_model in [DampingModel::ModalConstant, DampingModel::ElementContact] {
            all.push(Params { contact_model, damping_model, ..Params::default() });
        }
        all.push(Params { contact_model, contact_damping_ratio: 0.1, ..Params::default() });
    }
    all
}

#[test]
fn contact_dampers_sit_on_the_lashes_on_top_of_the_damping_model() {
    // c = 2 zeta sqrt(k m_e) is linear in the ratio: against element damping
    // at 5 %, a contact ratio of 10 % is twice its lash dampers, and both
    // together three times.
    let element = Driveline::new(&Params { damping_model: DampingModel::ElementContact, ..Params::default() });
    let modal = Driveline::new(&Params { contact_damping_ratio: 0.1, ..Params::default() });
    let both = Driveline::new(&Params {
        damping_model: DampingModel::ElementContact,
        contact_damping_ratio: 0.1,
        ..Params::default()
    });
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    for l in 0..N_LASHES {
        let c = element.elements.lashes[l].damping;
        assert!(c > 0.0);
        assert!(close(modal.elements.lashes[l].damping, 2.0 * c), "lash {l}");
        assert!(close(both.elements.lashes[l].damping, 3.0 * c), "lash {l}");
    }
    // Nothing else gets a damper, and the modal matrix is the one without them.
    assert_eq!((modal.elements.clutch.damping, modal.elements.shafts[0].damping), (0.0, 0.0));
    assert_eq!(
        (both.elements.clutch.damping, both.elements.shafts[0].damping),
        (element.elements.clutch.damping, element.elements.shafts[0].damping)
    );
    assert_eq!(modal.damping, Driveline::new(&Params::default()).damping);
    assert!(modal.element_dampers && !Driveline::new(&Params::default()).element_dampers);
}

#[test]
fn the_lash_load_is_the_load_evaluate_reports() {
    let inputs = Inputs::constant(30.0, 0.0);
    for p in settings() {
        let d = Driveline::new(&p);
        for y in states(&d, 200) {
            let modes = d.modes_of(0.0, &y, &inputs);
            let loads = d.evaluate(0.0, &y, &modes, &inputs);
            for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
                assert_eq!(
                    d.lash_load(l, &y, &modes).to_bits(),
                    loads.element[e].to_bits(),
                    "{:?} {:?} lash {l}",
                    p.contact_model,
                    p.damping_model
                );
            }
        }
    }
}

#[test]
fn the_elements_take_from_the_bodies_the_power_they_store_and_dissipate() {
    // No drags, road load, friction or modal damping, no engine torque: the
    // bodies' power sum I_b a_b w_b is minus the elements' load times rate.
    let p = Params {
        drag_input_shaft: 0.0,
        drag_output_shaft: 0.0,
        drag_differential: 0.0,
        road_load_enabled: false,
        clutch_h1: 0.0,
        clutch_h2: 0.0,
        damping_model: DampingModel::ElementContact,
        ..Params::default()
    };
    let inputs = Inputs::constant(0.0, 0.0);
    for contact_model in [ContactModel::Exact, ContactModel::Smoothed] {
        let d = Driveline::new(&Params { contact_model, ..p.clone() });
        let inertia = p.inertias();
        for y in states(&d, 200) {
            let modes = d.modes_of(0.0, &y, &inputs);
            let loads = d.evaluate(0.0, &y, &modes, &inputs);
            let bodies: f64 = (0..N_BODIES).map(|b| inertia[b] * loads.accel[b] * y[SPEED + b]).sum();
            let elements: f64 = (0..N_ELEMENTS).map(|e| loads.element[e] * loads.rates[e]).sum();
            let scale: f64 = (0..N_BODIES).map(|b| (inertia[b] * loads.accel[b] * y[SPEED + b]).abs()).sum();
            // Round-off of sums of terms up to `scale`.
            assert!((bodies + elements).abs() < 1e-12 * scale, "{contact_model:?}: {bodies} vs {elements}");
        }
    }
}

#[test]
fn the_quasi_static_start_moves_rigidly() {
    for p in settings() {
        let d = Driveline::new(&p);
        let inputs = Inputs::constant(-20.0, 0.0);
        let y = d.quasi_static_state(p.initial_engine_speed, 0.0, &inputs);
        let modes = d.modes_of(0.0, &y, &inputs);
        let loads = d.evaluate(0.0, &y, &modes, &inputs);
        let n = p.rigid_speed_ratios();
        // Every body at the engine's acceleration through the ratios, every
        // deflection at rest (round-off of speeds of 260 rad/s through the radii).
        for (b, (a, n)) in loads.accel.iter().zip(n).enumerate() {
            assert!((a - loads.accel[0] * n).abs() < 1e-9 * loads.accel[0].abs(), "{:?} body {b}", p.contact_model);
        }
        assert!(loads.rates.iter().all(|r| r.abs() < 1e-12), "{:?}", loads.rates);
        if p.contact_model == ContactModel::Exact {
            assert_eq!(modes.friction, Friction::Stick);
        }
    }
}

#[test]
fn the_modes_of_a_state_give_its_switching_functions_their_expected_signs() {
    let inputs = Inputs::constant(30.0, 0.0);
    let d = Driveline::new(&Params::default());
    let (mut g, mut s) = ([0.0; Driveline::EVENT_COUNT], [0.0; Driveline::EVENT_COUNT]);
    let mut sticking = 0;
    for y in states(&d, 400) {
        let modes = d.modes_of(0.0, &y, &inputs);
        d.switching(0.0, &y, &modes, &inputs, &mut g);
        d.expected_signs(&modes, &mut s);
        sticking += usize::from(modes.friction == Friction::Stick);
        for i in 0..Driveline::EVENT_COUNT {
            assert!(g[i] * s[i] >= 0.0, "event {i}: g {} expected {} in {modes:?}", g[i], s[i]);
        }
    }
    assert!(sticking > 0, "some states stick");
}

#[test]
fn a_crossing_changes_the_modes_to_those_beyond_it() {
    // For each lash flank and clutch stage boundary: a state just past it, in
    // the modes just before it, switched at that function, has the modes
    // modes_of finds there.
    let inputs = Inputs::constant(30.0, 0.0);
    let d = Driveline::new(&Params::default());
    let y0 = states(&d, 1)[0];
    let mut boundaries: Vec<(usize, usize, f64)> = Vec::new();
    for (l, &e) in LASH_ELEMENTS.iter().enumerate() {
        let b = d.elements.lashes[l].half_play;
        boundaries.push((2 * l, e, b));
        boundaries.push((2 * l + 1, e, -b));
    }
    let c = d.clutch();
    for (k, phi) in [c.phi12, 0.0, c.phi11].into_iter().enumerate() {
        boundaries.push((CLUTCH_EVENTS + k, CLUTCH, phi));
    }
    for (event, e, x) in boundaries {
        for side in [-1.0, 1.0] {
            let eps = 1e-9 * d.error_scale(e);
            let (mut before, mut after) = (y0, y0);
            before[e] = x - side * eps;
            after[e] = x + side * eps;
            let mut modes = d.modes_of(0.0, &before, &inputs);
            d.switch(0.0, &after, &mut modes, &inputs, event);
            let expected = d.modes_of(0.0, &after, &inputs);
            assert_eq!((modes.lash, modes.stage), (expected.lash, expected.stage), "event {event} from side {side}");
        }
    }
}

#[test]
fn a_retune_gives_the_driveline_a_fresh_build_gives() {
    let p = Params::default();
    let d = Driveline::new(&p);
    let tunings: [fn(&mut Params); 4] = [
        |p| p.road_grade = 0.04,
        |p| p.brake_torque = 250.0,
        |p| p.oil_temperature = 40.0,
        // Not tunable, but the retune must still see it: new modes.
        |p| p.damping_ratio = 0.08,
    ];
    for tune in tunings {
        let mut q = p.clone();
        tune(&mut q);
        // Debug prints every float in its shortest exact form: equal text is
        // equal bits.
        assert_eq!(format!("{:?}", d.retuned(&q)), format!("{:?}", Driveline::new(&q)));
    }
}

#[test]
fn a_retune_of_the_road_solves_no_eigenproblem() {
    let p = Params::default();
    let d = Driveline::new(&p);
    let before = linear::eigen_solves_on_this_thread();
    let q = Params { road_grade: 0.05, brake_torque: 10.0, oil_temperature: 60.0, ..p.clone() };
    let _ = d.retuned(&q);
    assert_eq!(linear::eigen_solves_on_this_thread(), before);
    let stiffer = Params { damping_ratio: 0.1, ..p };
    let _ = d.retuned(&stiffer);
    assert_eq!(linear::eigen_solves_on_this_thread(), before + 1, "a new damping ratio needs the modes");
}

/// The relative coordinates a Model Exchange host integrates: the deflection
/// rates and the wheel speed give back the body speeds, and a rigid rotation
/// has no deflection rate.
#[test]
fn speeds_come_back_from_the_deflection_rates() {
    let d = Driveline::new(&Params::default());
    for y in states(&d, 40) {
        let w = &y[SPEED..];
        let back = d.speeds_from_rates(&d.deflection_rates(w), w[WHEELS]);
        for (b, (got, want)) in back.iter().zip(w).enumerate() {
            // Each step back up the chain adds one rounding of a product of
            // ~300 rad/s: a few ulps of it.
            assert!((got - want).abs() <= 1e-12 * want.abs().max(1.0), "body {b}: {got} against {want}");
        }
    }
    let rigid = d.params.rigid_speed_ratios().map(|n| 200.0 * n);
    assert!(d.deflection_rates(&rigid).iter().all(|r| r.abs() < 1e-12), "a rigid rotation deflects nothing");
}
