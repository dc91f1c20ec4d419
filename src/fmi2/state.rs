//! FMU states: in-memory snapshots (`fmi2GetFMUstate`) and their portable,
//! versioned byte form (`fmi2SerializeFMUstate`).
//!
//! Byte format, little-endian:
//! `"DCLKSTAT"` | format version u32 | layout hash u64 | payload length u64 |
//! payload | FNV-1a checksum u64 of everything before it.
//! The layout hash covers the variable table and the state size, so bytes from a
//! build with another parameter layout are rejected rather than misread.

use super::instance::{Instance, State, validate_parameters};
use super::variables::{Access, VARIABLES};
use crate::metrics::ClunkMetrics;
use crate::model::clutch::Stage;
use crate::model::driveline::{Friction, Inputs, Modes, N_STATES};
use crate::model::lash::Contact;
use crate::model::params::Params;
use crate::simulation::{ImpactCounts, Simulation, SimulationState};
use crate::solver::Stats;

pub const SNAPSHOT_MAGIC: u64 = 0x4443_4c4b_534e_4150;
const BYTES_MAGIC: &[u8; 8] = b"DCLKSTAT";
/// 2: clunk-metric slots reordered for the impact-pulse definitions.
const FORMAT_VERSION: u32 = 2;

/// Everything of an instance that a restore brings back (not its name or logger).
#[derive(Clone)]
pub struct Snapshot {
    pub magic: u64,
    pub state: State,
    pub params: Params,
    pub inputs: [f64; 2],
    pub input_rates: [f64; 2],
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub last_successful_time: f64,
    pub sim: Option<SimulationState>,
}

impl Snapshot {
    pub fn take(inst: &Instance) -> Snapshot {
        Snapshot {
            magic: SNAPSHOT_MAGIC,
            state: inst.state,
            params: inst.params.clone(),
            inputs: inst.inputs,
            input_rates: inst.input_rates,
            start_time: inst.start_time,
            stop_time: inst.stop_time,
            last_successful_time: inst.last_successful_time,
            sim: inst.sim.as_ref().map(|s| s.snapshot()),
        }
    }

    pub fn restore_into(&self, inst: &mut Instance) {
        // Rolling back under the same parameters (the usual case) keeps the
        // model built from them.
        let same_parameters = inst.params == self.params;
        let reusable = inst.sim.take().filter(|_| same_parameters);
        inst.state = self.state;
        inst.params = self.params.clone();
        inst.inputs = self.inputs;
        inst.input_rates = self.input_rates;
        inst.start_time = self.start_time;
        inst.stop_time = self.stop_time;
        inst.last_successful_time = self.last_successful_time;
        inst.sim = self.sim.as_ref().map(|s| match reusable {
            Some(mut sim) => {
                sim.rewind(s);
                sim
            }
            None => Simulation::restore(&self.params, s),
        });
        inst.invalidate_caches();
    }

    pub fn to_bytes(&self) -> Vec<u8> {
        let mut p = Writer(Vec::with_capacity(1024));
        p.u8(self.state as u8);
        for x in [self.start_time, self.last_successful_time] {
            p.f64(x);
        }
        p.opt_f64(self.stop_time);
        for x in self.inputs.iter().chain(&self.input_rates) {
            p.f64(*x);
        }
        for v in VARIABLES {
            match v.access {
                Access::RealParam { get, .. } => p.f64(get(&self.params)),
                Access::IntParam { get, .. } => p.f64(f64::from(get(&self.params))),
                Access::BoolParam { get, .. } => p.f64(f64::from(u8::from(get(&self.params)))),
                _ => {}
            }
        }
        match &self.sim {
            None => p.u8(0),
            Some(s) => {
                p.u8(1);
                p.f64(s.t);
                s.y.iter().for_each(|x| p.f64(*x));
                match &s.k1 {
                    None => p.u8(0),
                    Some(k) => {
                        p.u8(1);
                        k.iter().for_each(|x| p.f64(*x));
                    }
                }
                p.f64(s.h);
                p.f64(s.err_old);
                for c in [s.stats.accepted_steps, s.stats.rejected_steps, s.stats.rhs_evaluations, s.stats.events] {
                    p.u64(c);
                }
                s.modes.lash.iter().for_each(|c| p.u8(c.as_i32() as i8 as u8));
                p.u8(s.modes.stage as u8);
                p.u8(match s.modes.friction {
                    Friction::Stick => 0,
                    Friction::Slip(1) => 1,
                    Friction::Slip(_) => 2,
                });
                let i = &s.inputs;
                for x in [i.engine_torque, i.engine_torque_rate, i.road_drag, i.road_drag_rate, i.reference_time] {
                    p.f64(x);
                }
                s.impacts.count.iter().for_each(|c| p.u64(u64::from(*c)));
                s.metrics.to_array().iter().for_each(|x| p.f64(*x));
                s.last_contacts.iter().for_each(|c| p.u8(c.as_i32() as i8 as u8));
            }
        }
        let payload = p.0;
        let mut out = Writer(Vec::with_capacity(payload.len() + 40));
        out.0.extend_from_slice(BYTES_MAGIC);
        out.0.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.u64(layout_hash());
        out.u64(payload.len() as u64);
        out.0.extend_from_slice(&payload);
        let sum = fnv1a(&out.0);
        out.u64(sum);
        out.0
    }

    pub fn from_bytes(bytes: &[u8]) -> Result<Snapshot, String> {
        const HEADER: usize = 8 + 4 + 8 + 8;
        if bytes.len() < HEADER + 8 {
            return Err(format!("serialized state of {} bytes is too short to be one of this FMU's", bytes.len()));
        }
        if &bytes[..8] != BYTES_MAGIC {
            return Err("serialized state does not start with this FMU's marker: not a DrivelineClunk state".into());
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body) != u64::from_le_bytes(sum.try_into().expect("8 bytes")) {
            return Err("serialized state checksum mismatch: the bytes are truncated or corrupted".into());
        }
        let version = u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes"));
        if version != FORMAT_VERSION {
            return Err(format!("serialized state has format version {version}; this FMU reads version {FORMAT_VERSION}"));
        }
        let layout = u64::from_le_bytes(bytes[12..20].try_into().expect("8 bytes"));
        if layout != layout_hash() {
            return Err("serialized state comes from a build with another variable/parameter layout".into());
        }
        let len = u64::from_le_bytes(bytes[20..28].try_into().expect("8 bytes")) as usize;
        if len != body.len() - HEADER {
            return Err("serialized state length field disagrees with its size".into());
        }
        let mut r = Reader { b: &body[HEADER..], at: 0 };
        let state = State::from_bits(r.u8()?).ok_or("serialized state: unknown instance state")?;
        let start_time = r.f64()?;
        let last_successful_time = r.f64()?;
        let stop_time = r.opt_f64()?;
        let inputs = [r.f64()?, r.f64()?];
        let input_rates = [r.f64()?, r.f64()?];
        let times_ok = start_time.is_finite()
            && last_successful_time.is_finite()
            && stop_time.is_none_or(|stop| stop.is_finite() && stop >= start_time);
        if !times_ok {
            return Err("serialized state: non-finite or inconsistent start, stop or last successful time".into());
        }
        check_inputs(&inputs, &input_rates)?;
        let mut params = Params::default();
        for v in VARIABLES {
            match v.access {
                Access::RealParam { set, .. } => set(&mut params, r.f64()?),
                Access::IntParam { set, .. } => {
                    let x = r.f64()?;
                    if x.fract() != 0.0 || !set(&mut params, x as i32) {
                        return Err(format!("serialized state: invalid value {x} for {}", v.name));
                    }
                }
                Access::BoolParam { set, .. } => set(&mut params, r.f64()? != 0.0),
                _ => {}
            }
        }
        validate_parameters(&params).map_err(|e| format!("serialized state: {e}"))?;
        let sim = match r.u8()? {
            0 => None,
            1 => {
                let t = r.f64()?;
                let mut y = [0.0; N_STATES];
                for x in &mut y {
                    *x = r.f64()?;
                }
                let k1 = match r.u8()? {
                    0 => None,
                    1 => {
                        let mut k = [0.0; N_STATES];
                        for x in &mut k {
                            *x = r.f64()?;
                        }
                        Some(k)
                    }
                    _ => return Err("serialized state: bad derivative flag".into()),
                };
                let h = r.f64()?;
                let err_old = r.f64()?;
                let stats = Stats { accepted_steps: r.u64()?, rejected_steps: r.u64()?, rhs_evaluations: r.u64()?, events: r.u64()? };
                let mut lash = [Contact::Free; 4];
                for c in &mut lash {
                    *c = Contact::from_i32(r.u8()? as i8 as i32).ok_or("serialized state: bad contact state")?;
                }
                let stage = Stage::from_index(r.u8()?).ok_or("serialized state: bad clutch stage")?;
                let friction = match r.u8()? {
                    0 => Friction::Stick,
                    1 => Friction::Slip(1),
                    2 => Friction::Slip(-1),
                    _ => return Err("serialized state: bad friction state".into()),
                };
                let inputs = Inputs {
                    engine_torque: r.f64()?,
                    engine_torque_rate: r.f64()?,
                    road_drag: r.f64()?,
                    road_drag_rate: r.f64()?,
                    reference_time: r.f64()?,
                };
                let mut impacts = ImpactCounts::default();
                for c in &mut impacts.count {
                    *c = u32::try_from(r.u64()?).map_err(|_| "serialized state: impact count out of range")?;
                }
                let mut m = [0.0; 13];
                for x in &mut m {
                    *x = r.f64()?;
                }
                let metrics = ClunkMetrics::from_array(&m).ok_or("serialized state: bad clunk-metric counters")?;
                let mut last_contacts = [Contact::Free; 4];
                for c in &mut last_contacts {
                    *c = Contact::from_i32(r.u8()? as i8 as i32).ok_or("serialized state: bad contact state")?;
                }
                let i = &inputs;
                let all_finite = [t, h, err_old, i.engine_torque, i.engine_torque_rate, i.road_drag, i.road_drag_rate, i.reference_time]
                    .iter()
                    .chain(&y)
                    .chain(k1.iter().flatten())
                    .all(|x| x.is_finite());
                if !all_finite {
                    return Err("serialized state: non-finite time, input or state".into());
                }
                Some(SimulationState { t, y, k1, h, err_old, stats, modes: Modes { lash, stage, friction }, inputs, impacts, metrics, last_contacts })
            }
            _ => return Err("serialized state: bad simulation flag".into()),
        };
        if r.at != r.b.len() {
            return Err("serialized state: trailing bytes".into());
        }
        Ok(Snapshot { magic: SNAPSHOT_MAGIC, state, params, inputs, input_rates, start_time, stop_time, last_successful_time, sim })
    }
}

/// The inputs as fmi2SetReal would have taken them: finite and in their declared
/// ranges; their rates finite.
fn check_inputs(inputs: &[f64; 2], rates: &[f64; 2]) -> Result<(), String> {
    for v in VARIABLES {
        if let Access::Input { slot, .. } = v.access {
            let x = inputs[slot as usize];
            let in_range = x.is_finite() && v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m);
            if !in_range || !rates[slot as usize].is_finite() {
                return Err(format!("serialized state: input {} = {x} (rate {}) is not one fmi2SetReal accepts", v.name, rates[slot as usize]));
            }
        }
    }
    Ok(())
}

fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Hash of the names, types and order of the serialised parameters and the state size.
fn layout_hash() -> u64 {
    let mut s = format!("N_STATES={N_STATES};");
    for v in VARIABLES {
        if matches!(v.access, Access::RealParam { .. } | Access::IntParam { .. } | Access::BoolParam { .. }) {
            s.push_str(v.name);
            s.push(';');
        }
    }
    fnv1a(s.as_bytes())
}

struct Writer(Vec<u8>);
impl Writer {
    fn u8(&mut self, x: u8) {
        self.0.push(x);
    }
    fn u64(&mut self, x: u64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn f64(&mut self, x: f64) {
        self.0.extend_from_slice(&x.to_le_bytes());
    }
    fn opt_f64(&mut self, x: Option<f64>) {
        self.u8(u8::from(x.is_some()));
        self.f64(x.unwrap_or(0.0));
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}
impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let s = self.b.get(self.at..self.at + n).ok_or("serialized state ends early")?;
        self.at += n;
        Ok(s)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    fn opt_f64(&mut self) -> Result<Option<f64>, String> {
        let flag = self.u8()?;
        let x = self.f64()?;
        match flag {
            0 => Ok(None),
            1 => Ok(Some(x)),
            _ => Err("serialized state: bad option flag".into()),
        }
    }
}
