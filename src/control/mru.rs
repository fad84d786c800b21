//! What the controller knows of the vessels: the motion reference unit's
//! delayed, noisy view of the crane vessel's pose, and the supply deck's.
#[allow(clippy::wildcard_imports)]
use super::*;
use crate::sea::DOFS;

/// The MRU's view of a pose at `t`: the pose at `t − latency`.
pub(super) fn mru_pose(model: &Model, t: f64, latency: f64) -> Pose {
    mru_pose_noisy(model, t, latency, [0.0; DOFS])
}

/// The MRU's view with `noise` (six values in mode order: surge, sway,
/// heave [m], roll, pitch, yaw [rad]) added: an MRU with a position
/// reference gives all six (yaw as the heading's change).
pub(super) fn mru_pose_noisy(model: &Model, t: f64, latency: f64, noise: [f64; DOFS]) -> Pose {
    let m = model.sea.vessel_motion((t - latency).max(0.0)).dofs();
    crate::sea::SeaModel::vessel_pose(&crate::sea::VesselMotion::from_dofs(std::array::from_fn(
        |d| m[d] + noise[d],
    )))
}

/// The MRU's white noise at mechanics step `step`: Gaussian (Box–Muller) from
/// a generator seeded by the step alone, so it is the same every run and
/// independent of everything else.
pub(super) fn mru_noise(c: &ControlModel, step: u64) -> [f64; DOFS] {
    use rand::{RngExt, SeedableRng};
    if c.mru_noise_m == 0.0 && c.mru_noise_rad == 0.0 {
        return [0.0; DOFS];
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(step ^ 0x6d72_755f_6e6f_6973);
    let mut gauss = || {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    // heave, roll, pitch drawn first (their values of the three-DOF MRU), then
    // surge, sway (the translations' noise) and yaw (the angles')
    let (heave, roll, pitch) = (gauss(), gauss(), gauss());
    let (surge, sway, yaw) = (gauss(), gauss(), gauss());
    [
        c.mru_noise_m * surge,
        c.mru_noise_m * sway,
        c.mru_noise_m * heave,
        c.mru_noise_rad * roll,
        c.mru_noise_rad * pitch,
        c.mru_noise_rad * yaw,
    ]
}

pub(super) fn supply_pose(model: &Model, t: f64, latency: f64) -> Pose {
    model
        .sea
        .supply_pose((t - latency).max(0.0))
        .unwrap_or(Pose::IDENTITY)
}

/// [`Frame::SupplyHeave`]: the height the supply vessel's pose `supply`
/// gives the point of its frame that lies at `p` (world) in calm water.
pub(super) fn supply_heave_m(model: &Model, supply: &Pose, p: DVec3) -> f64 {
    let calm = model.sea.supply_calm_pose().unwrap_or(Pose::IDENTITY);
    supply.transform_point(calm.inverse_transform_point(p)).z - p.z
}
