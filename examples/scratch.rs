use driveline_clunk::model::{Inputs, Params};
use driveline_clunk::scenarios::*;
use driveline_clunk::simulation::Simulation;
fn main() {
    let mut p = Params::default();
    if std::env::args().any(|a| a == "smooth") { p.contact_model = driveline_clunk::model::ContactModel::Smoothed; }
    if let Some(t) = std::env::args().find_map(|a| a.strip_prefix("tol=").map(|s| s.parse::<f64>().unwrap())) { p.tolerance = t; }
    let ev = TorqueEvent::new(Event::TipIn, Shape::Ramp, 0.1);
    let (t0, _) = ev.torque(0.0);
    let mut sim = Simulation::new(&p, 0.0, Inputs::constant(t0, 0.0));
    let md = driveline_clunk::linear::modes(&p);
    println!("freqs {:?}", md.elastic_frequencies_hz());
    let o = sim.observe();
    println!("init {:?}", o);
    let start = std::time::Instant::now();
    let dt = 1e-3;
    let mut peak = f64::MIN; let mut minv = f64::MAX;
    for k in 0..600 {
        let t = k as f64 * dt;
        let (u, du) = ev.torque(t);
        sim.set_inputs(Inputs { engine_torque: u, engine_torque_rate: du, road_drag: 0.0, road_drag_rate: 0.0, reference_time: t });
        sim.advance_to(t + dt).unwrap();
        let o = sim.observe();
        let tfd = o.loads.element[4] * p.final_drive_radius_wheel;
        peak = peak.max(tfd); minv = minv.min(tfd);
        if k % 20 == 0 || (k > 95 && k < 200 && k % 5 == 0) {
            println!("t={:.3} Te={:.1} w0={:.3} tfd={:.2} tc={:.2} contacts={:?} stick={} dC={:.5} aDF={:.1}", o.time, o.loads.engine_torque, o.speed[0], tfd, o.loads.element[0], o.contact.map(|c| c as i32), o.clutch_sticking, o.clutch_deflection, o.loads.accel[5]);
        }
    }
    println!("wall {:?} stats {:?} peak {peak} min {minv} impacts {:?}", start.elapsed(), sim.stats(), sim.observe().impacts);
}
