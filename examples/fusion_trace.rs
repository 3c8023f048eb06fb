//! Diagnostic: `fusion_trace KIND SEED [PARAMS_JSON] [STEP_S]` prints, every STEP_S
//! (default 0.1 s), the tilt error (°), the bias error (°/s: whole and across the
//! vertical), whether the bias is known and the position error (cm).
use chahan::fusion::{Fusion, FusionParams};
use chahan::remote::sessions::{Kind, PlaySession, ScoredSession, emulated};
use nalgebra::Vector3;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let kind = args.next().unwrap_or_default();
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1);
    let params: FusionParams = match args.next() {
        Some(j) => serde_json::from_str(&j)?,
        None => FusionParams::default(),
    };
    let step: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(0.1);
    let kind = Kind::ALL.into_iter().find(|k| k.name() == kind).ok_or_else(|| anyhow::anyhow!("kind"))?;
    let session = PlaySession::new(kind, seed);
    let mut w = wiimote::Wiimote::connect(emulated(&session), wiimote::Config::default())?;
    let mut f = Fusion::new(params, None);
    let mut next = 0.0;
    let mut max_e = 0.0f64;
    while w.now() < session.seconds() {
        let Some(wiimote::Event::Sample(s)) = w.poll(std::time::Duration::from_millis(50))? else { continue };
        let Some(pose) = f.update(&s) else { continue };
        let truth = session.orientation_at(s.t).inverse_transform_vector(&Vector3::z());
        let e = pose.up.angle(&truth).to_degrees();
        max_e = max_e.max(e);
        if s.t >= next {
            next += step;
            let be = f.bias() - Vector3::from(session.gyro_bias);
            let across = (be - truth * truth.dot(&be)).norm().to_degrees();
            let pe = (pose.pose.position - session.displacement_at(s.t)).norm() * 100.0;
            let a = s.accel.map(|a| Vector3::from(a).norm()).unwrap_or(0.0);
            let g = s.gyro.map(|g| Vector3::from(g).norm().to_degrees()).unwrap_or(0.0);
            println!(
                "{:7.2} err {:6.2} (max {:6.2}) bias {:5.2} across {:5.2} known {} still {} |a| {:4.2} |w| {:7.1} pos {:5.2}",
                s.t,
                e,
                max_e,
                be.norm().to_degrees(),
                across,
                f.bias_known() as u8,
                pose.measured.still as u8,
                a,
                g,
                pe
            );
            max_e = 0.0;
        }
    }
    Ok(())
}
