//! The driveline's part of a serialised FMU state: the integrator, the
//! discrete modes, the inputs as last applied, impacts and clunk metrics.

use clunk_fmi2::snapshot::{Reader, Writer};

use crate::metrics::ClunkMetrics;
use crate::model::clutch::Stage;
use crate::model::driveline::{Friction, Inputs, Modes, N_STATES};
use crate::model::lash::Contact;
use crate::model::layout::N_LASHES;
use crate::simulation::{ImpactCounts, SimulationState};
use crate::solver::Stats;

const METRIC_SLOTS: usize = 13;

fn contact_byte(c: Contact) -> u8 {
    c.as_i32() as i8 as u8
}

fn contact(r: &mut Reader) -> Result<Contact, String> {
    Contact::from_i32(r.u8()? as i8 as i32).ok_or_else(|| "bad contact state".into())
}

pub fn write(s: &SimulationState, p: &mut Writer) {
    p.f64(s.t);
    p.f64s(&s.y);
    match &s.k1 {
        None => p.u8(0),
        Some(k) => {
            p.u8(1);
            p.f64s(k);
        }
    }
    p.f64(s.h);
    p.f64(s.err_old);
    for c in [s.stats.accepted_steps, s.stats.rejected_steps, s.stats.rhs_evaluations, s.stats.events] {
        p.u64(c);
    }
    s.modes.lash.iter().for_each(|c| p.u8(contact_byte(*c)));
    p.u8(s.modes.stage as u8);
    p.u8(match s.modes.friction {
        Friction::Stick => 0,
        Friction::Slip { direction: 1, .. } => 1,
        Friction::Slip { .. } => 2,
    });
    if let Friction::Slip { from, .. } = s.modes.friction {
        p.f64(from);
    }
    let i = &s.inputs;
    p.f64s(&[i.engine_torque, i.engine_torque_rate, i.road_drag, i.road_drag_rate, i.reference_time]);
    s.impacts.count.iter().for_each(|c| p.u64(u64::from(*c)));
    p.f64s(&s.metrics.to_array());
    s.last_contacts.iter().for_each(|c| p.u8(contact_byte(*c)));
}

pub fn read(r: &mut Reader) -> Result<SimulationState, String> {
    let t = r.finite("time")?;
    let y: [f64; N_STATES] = r.finite_array("state")?;
    let k1 = match r.u8()? {
        0 => None,
        1 => Some(r.finite_array::<N_STATES>("derivative")?),
        _ => return Err("bad derivative flag".into()),
    };
    let h = r.finite("step size")?;
    let err_old = r.finite("error estimate")?;
    let stats =
        Stats { accepted_steps: r.u64()?, rejected_steps: r.u64()?, rhs_evaluations: r.u64()?, events: r.u64()? };
    let mut lash = [Contact::Free; N_LASHES];
    for c in &mut lash {
        *c = contact(r)?;
    }
    let stage = Stage::from_index(r.u8()?).ok_or("bad clutch stage")?;
    let friction = match r.u8()? {
        0 => Friction::Stick,
        1 => Friction::slip(1, r.finite("slip start")?),
        2 => Friction::slip(-1, r.finite("slip start")?),
        _ => return Err("bad friction state".into()),
    };
    let [engine_torque, engine_torque_rate, road_drag, road_drag_rate, reference_time] = r.finite_array("input")?;
    let inputs = Inputs { engine_torque, engine_torque_rate, road_drag, road_drag_rate, reference_time };
    let mut impacts = ImpactCounts::default();
    for c in &mut impacts.count {
        *c = u32::try_from(r.u64()?).map_err(|_| "impact count out of range")?;
    }
    let mut m = [0.0; METRIC_SLOTS];
    for x in &mut m {
        *x = r.f64()?;
    }
    let metrics = ClunkMetrics::from_array(&m).ok_or("bad clunk-metric counters")?;
    let mut last_contacts = [Contact::Free; N_LASHES];
    for c in &mut last_contacts {
        *c = contact(r)?;
    }
    Ok(SimulationState {
        t,
        y,
        k1,
        h,
        err_old,
        stats,
        modes: Modes { lash, stage, friction },
        inputs,
        impacts,
        metrics,
        last_contacts,
    })
}
