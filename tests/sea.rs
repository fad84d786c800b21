//! Guarantees the sea is what the scene asks for: the synthesised JONSWAP
//! elevation has the target Hs and Tp, a still sea leaves the vessel exactly
//! at rest, a regular wave between a RAO table's points moves each of the six
//! DOFs by the table's interpolated value (amplitude and phase, WAMIT's lead
//! convention), the default hull (capytaine) moves with the water in a long
//! wave and lags it in a short one, a 3 h JONSWAP sea has each DOF's
//! frequency-domain deviation, the same seed gives the same sea, and the crane
//! feels the moving deck.

use std::f64::consts::TAU;

use cranetwin::app::{RunRequest, run};
use cranetwin::sea::{JonswapParams, SeaModel, WaveField};
use cranetwin::sim::Signals;

fn run_text(text: &str, duration_s: f64) -> Signals {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).expect("write");
    match run(&RunRequest {
        scene: path,
        duration_s: Some(duration_s),
        ..RunRequest::default()
    }) {
        Ok(o) => o.signals,
        Err(e) => panic!("{e:#}"),
    }
}

/// Welch periodogram of `x` sampled at `dt` at bin frequencies j/(n·dt), j = 1..n/2.
fn welch(x: &[f64], dt: f64, n: usize) -> Vec<(f64, f64)> {
    let segments = x.len() / n;
    let mut psd = vec![0.0; n / 2];
    for s in 0..segments {
        let seg = &x[s * n..(s + 1) * n];
        for (j, p) in psd.iter_mut().enumerate() {
            let f = (j + 1) as f64 / (n as f64 * dt);
            let (mut re, mut im) = (0.0, 0.0);
            for (i, v) in seg.iter().enumerate() {
                let hann = 0.5 - 0.5 * (TAU * i as f64 / n as f64).cos();
                let a = TAU * f * i as f64 * dt;
                re += v * hann * a.cos();
                im -= v * hann * a.sin();
            }
            *p += re * re + im * im;
        }
    }
    psd.iter()
        .enumerate()
        .map(|(j, p)| ((j + 1) as f64 / (n as f64 * dt), p / segments as f64))
        .collect()
}

#[test]
fn jonswap_record_has_the_target_tp_and_spectrum_shape() {
    let (hs, tp) = (2.0, 8.0);
    let field = WaveField::jonswap(&JonswapParams {
        hs_m: hs,
        tp_s: tp,
        gamma: 3.3,
        direction_rad: 0.0,
        spreading_s: 0.0,
        components: 256,
        seed: 42,
    });
    // 3 hours at 0.5 s at the origin
    let dt = 0.5;
    let x: Vec<f64> = (0..21_600)
        .map(|i| field.elevation_m(0.0, 0.0, i as f64 * dt))
        .collect();
    // Tp: the periodogram's peak, within one frequency bin of 1/Tp
    let n = 512;
    let psd = welch(&x, dt, n);
    let (f_peak, _) = psd
        .iter()
        .copied()
        .fold((0.0, f64::MIN), |b, p| if p.1 > b.1 { p } else { b });
    let bin = 1.0 / (n as f64 * dt);
    assert!(
        (f_peak - 1.0 / tp).abs() <= bin,
        "peak at {f_peak} Hz vs {} Hz (bin {bin})",
        1.0 / tp
    );
    // the shape: how the record's energy spreads over bands around the peak
    // equals the JONSWAP formula's (written out here, γ = 3.3), and differs
    // from a Pierson–Moskowitz sea (γ = 1) by far more than the tolerance.
    // (Hs itself is scaled exactly by construction, so it tests nothing.)
    let fp = 1.0 / tp;
    let bands = [(0.6, 0.9), (0.9, 1.1), (1.1, 1.5), (1.5, 3.0)];
    let analytic = |gamma: f64| {
        let s = |f: f64| {
            let sigma = if f <= fp { 0.07 } else { 0.09 };
            let r = (-(f - fp).powi(2) / (2.0 * sigma * sigma * fp * fp)).exp();
            f.powi(-5) * (-1.25 * (fp / f).powi(4)).exp() * gamma.powf(r)
        };
        let integral = |a: f64, b: f64| {
            let m = 2000;
            (0..m)
                .map(|k| s(a + (k as f64 + 0.5) * (b - a) / m as f64) * (b - a) / m as f64)
                .sum::<f64>()
        };
        let total = integral(0.3 * fp, 5.0 * fp);
        bands.map(|(a, b)| integral(a * fp, b * fp) / total)
    };
    let measured = {
        let total: f64 = psd.iter().map(|p| p.1).sum();
        bands.map(|(a, b)| {
            psd.iter()
                .filter(|(f, _)| *f >= a * fp && *f < b * fp)
                .map(|p| p.1)
                .sum::<f64>()
                / total
        })
    };
    let (jonswap, pm) = (analytic(3.3), analytic(1.0));
    for k in 0..bands.len() {
        let tol = 0.1 * jonswap[k] + 0.01;
        assert!(
            (measured[k] - jonswap[k]).abs() < tol,
            "band {:?}: {:.3} of the energy, JONSWAP says {:.3}",
            bands[k],
            measured[k],
            jonswap[k]
        );
    }
    assert!(
        (pm[1] - jonswap[1]).abs() > 3.0 * (0.1 * jonswap[1] + 0.01),
        "the peak band separates γ = 3.3 from γ = 1: {} vs {}",
        jonswap[1],
        pm[1]
    );
}

/// Amplitude and phase of `x` (sampled at `dt` from t = `t0`) at ω, as
/// `x ≈ A·cos(ωt + θ)`, by projection over a whole number of periods.
fn harmonic(x: Vec<f64>, dt: f64, t0: f64, omega: f64) -> (f64, f64) {
    let periods = ((x.len() as f64 * dt) * omega / TAU).floor();
    let n = (periods * TAU / omega / dt).round() as usize;
    let (mut c, mut s) = (0.0, 0.0);
    for (i, v) in x[..n].iter().enumerate() {
        let t = t0 + i as f64 * dt;
        c += v * (omega * t).cos();
        s += v * (omega * t).sin();
    }
    let (c, s) = (2.0 * c / n as f64, 2.0 * s / n as f64);
    // A cos(ωt + θ) = A cos θ cos ωt − A sin θ sin ωt
    (c.hypot(s), (-s).atan2(c))
}

fn wrap_deg(d: f64) -> f64 {
    (d + 180.0).rem_euclid(360.0) - 180.0
}

/// One table line of `PER BETA I MOD PHA RE IM`.
fn table_line(per: f64, beta: f64, mode: usize, z: (f64, f64)) -> String {
    format!(
        "{per} {beta} {mode} {} {} {} {}\n",
        z.0.hypot(z.1),
        z.1.atan2(z.0).to_degrees(),
        z.0,
        z.1
    )
}

/// A synthetic table: a distinct complex value for every period, heading and
/// mode, smooth enough to be a hull's and far from the parametric model's.
fn synthetic_value(per: f64, beta_deg: f64, mode: usize) -> (f64, f64) {
    let (b, m) = (beta_deg.to_radians(), mode as f64);
    let scale = if mode >= 4 { 0.02 } else { 1.0 };
    (
        scale * (0.3 + 0.05 * per * (b + 0.3 * m).cos()),
        scale * (0.1 * m - 0.02 * per * (0.5 * b).sin()),
    )
}

#[test]
fn a_regular_wave_between_table_points_moves_each_dof_by_the_interpolated_value() {
    let dir = tempfile::tempdir().expect("tmp");
    let (periods, headings) = (
        [6.0, 8.0, 10.0, 12.0],
        [0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0],
    );
    let mut table = String::from("");
    for per in periods {
        for beta in headings {
            for mode in 1..=6 {
                table += &table_line(per, beta, mode, synthetic_value(per, beta, mode));
            }
        }
    }
    std::fs::write(dir.path().join("hull.4"), table).expect("write");
    // a 9 s wave at 75° (between 8 and 10 s, between 60° and 90°), height 2 m, phase 40°
    let (period, beta, a, phase_deg) = (9.0_f64, 75.0_f64, 1.0, 40.0_f64);
    let scene = format!(
        "{CRANE}[vessel]\nrao_table = \"hull.4\"\n[sea]\nkind = \"regular\"\nheight_m = {}\nperiod_s = {period}\nphase_deg = {phase_deg}\ndirection_deg = {beta}\nramp_s = 0.0\n",
        2.0 * a
    );
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, scene).expect("write");
    let signals = match run(&RunRequest {
        scene: path,
        duration_s: Some(60.0),
        ..RunRequest::default()
    }) {
        Ok(o) => o.signals,
        Err(e) => panic!("{e:#}"),
    };
    // the expected value, bilinear in ω and β from the four neighbours (written
    // here from the table's own numbers, not through the twin's interpolation)
    let omega = TAU / period;
    let (w8, w10) = (TAU / 8.0, TAU / 10.0);
    let fw = (omega - w10) / (w8 - w10);
    let fb = (beta - 60.0) / 30.0;
    let t = signals.column("t").expect("t");
    let dt = t[1] - t[0];
    let eta = signals.column("wave_elevation_m").expect("eta");
    let (ea, ep) = harmonic(eta, dt, t[0], omega);
    assert!(
        (ea - a).abs() < 1e-4,
        "the wave's amplitude {ea} at the origin"
    );
    assert!(
        wrap_deg(ep.to_degrees() - phase_deg).abs() < 0.05,
        "the wave's phase {ep}"
    );
    for (mode, column) in [
        (1, "vessel_surge_m"),
        (2, "vessel_sway_m"),
        (3, "vessel_heave_m"),
        (4, "vessel_roll_deg"),
        (5, "vessel_pitch_deg"),
        (6, "vessel_yaw_deg"),
    ] {
        let v = |per: f64, b: f64| synthetic_value(per, b, mode);
        let lerp =
            |x: (f64, f64), y: (f64, f64), f: f64| (x.0 + (y.0 - x.0) * f, x.1 + (y.1 - x.1) * f);
        let at10 = lerp(v(10.0, 60.0), v(10.0, 90.0), fb);
        let at8 = lerp(v(8.0, 60.0), v(8.0, 90.0), fb);
        let x = lerp(at10, at8, fw);
        let unit = if mode >= 4 {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        let (want_amp, want_phase) = (
            a * x.0.hypot(x.1) * unit,
            x.1.atan2(x.0).to_degrees() + phase_deg,
        );
        let (amp, phase) = harmonic(signals.column(column).expect("column"), dt, t[0], omega);
        assert!(
            (amp / want_amp - 1.0).abs() < 0.005,
            "{column}: amplitude {amp} against the table's {want_amp}"
        );
        assert!(
            wrap_deg(phase.to_degrees() - want_phase).abs() < 0.5,
            "{column}: phase {}° against the table's {want_phase}° (a lead on the wave)",
            phase.to_degrees()
        );
    }
}

/// The default crane vessel's table (capytaine), as the scenes name it.
/// (Relative to the asset folder: the scene is written to a temporary one.)
const CRANE_VESSEL_TABLE: &str = "[vessel]\nrao_table = \"rao/crane_vessel.4\"\n";

fn with_default_table(sea: &str) -> String {
    format!("{CRANE}{CRANE_VESSEL_TABLE}{sea}")
}

#[test]
fn in_a_long_wave_the_hull_moves_with_the_water_and_in_a_short_one_heave_lags() {
    // 30 s beam wave: heave follows the elevation and sway the water's
    // horizontal excursion (a·sin ωt for η = a·cos ωt: a quarter period behind)
    let long = run_text(
        &with_default_table(
            "[sea]\nkind = \"regular\"\nheight_m = 2.0\nperiod_s = 30.0\ndirection_deg = 90.0\nramp_s = 0.0\n",
        ),
        120.0,
    );
    let (t, omega) = (long.column("t").expect("t"), TAU / 30.0);
    let dt = t[1] - t[0];
    let (ea, ep) = harmonic(
        long.column("wave_elevation_m").expect("eta"),
        dt,
        t[0],
        omega,
    );
    let (ha, hp) = harmonic(
        long.column("vessel_heave_m").expect("heave"),
        dt,
        t[0],
        omega,
    );
    let (sa, sp) = harmonic(long.column("vessel_sway_m").expect("sway"), dt, t[0], omega);
    assert!(
        (ha / ea - 1.0).abs() < 0.03,
        "heave {ha} m in a {ea} m wave"
    );
    assert!(
        wrap_deg((hp - ep).to_degrees()).abs() < 3.0,
        "heave in phase with the wave: {}°",
        (hp - ep).to_degrees()
    );
    assert!(
        (sa / ea - 1.0).abs() < 0.05,
        "sway {sa} m: the water's excursion is {ea} m"
    );
    assert!(
        (wrap_deg((sp - ep).to_degrees()) + 90.0).abs() < 5.0,
        "sway a quarter period behind the elevation: {}°",
        (sp - ep).to_degrees()
    );
    // a 6 s beam wave, just above the heave resonance (the RAO passes −90°
    // near 6.2 s, peaks at 7.5 s): heave lags the
    // elevation (in head seas the hull spans 1.6 wavelengths and the force's
    // sign flips, so heave there leads by 180° less)
    let short = run_text(
        &with_default_table(
            "[sea]\nkind = \"regular\"\nheight_m = 2.0\nperiod_s = 6.0\ndirection_deg = 90.0\nramp_s = 0.0\n",
        ),
        60.0,
    );
    let (t, omega) = (short.column("t").expect("t"), TAU / 6.0);
    let (_, ep) = harmonic(
        short.column("wave_elevation_m").expect("eta"),
        dt,
        t[0],
        omega,
    );
    let (ha, hp) = harmonic(
        short.column("vessel_heave_m").expect("heave"),
        dt,
        t[0],
        omega,
    );
    let lag = -wrap_deg((hp - ep).to_degrees());
    assert!(
        ha > 1e-3 && lag > 10.0 && lag < 180.0,
        "heave {ha} m lags the wave by {lag}° (causal)"
    );
}

#[test]
fn a_three_hour_jonswap_sea_has_each_dofs_frequency_domain_deviation() {
    // σ² = ∫|X(ω, β)|² S(ω) dω for a long-crested sea at β: the spectrum's
    // own density (JONSWAP, normalised to Hs over the synthesis band) against
    // three hours of the time domain sampled every 0.5 s
    let table = cranetwin::sea::RaoTable::read(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/rao/crane_vessel.4"),
        1.0,
    )
    .expect("table");
    let response = cranetwin::sea::HullResponse::Table(std::sync::Arc::new(table.clone()));
    let (hs, tp, beta) = (2.0, 8.0, 120f64.to_radians());
    let field = WaveField::jonswap(&JonswapParams {
        hs_m: hs,
        tp_s: tp,
        gamma: 3.3,
        direction_rad: beta,
        spreading_s: 0.0,
        components: 256,
        seed: 11,
    });
    let sea = SeaModel::new(field, response, 0.0);
    let (dt, n) = (0.5, (3.0 * 3600.0 / 0.5) as usize);
    let mut sum2 = [0.0; 6];
    for k in 0..n {
        let d = sea.vessel_motion(k as f64 * dt).dofs();
        for (s, v) in sum2.iter_mut().zip(d) {
            *s += v * v;
        }
    }
    // the frequency domain: S(ω) normalised so that 4√m0 = Hs over the band
    let wp = TAU / tp;
    let (lo, hi) = (
        cranetwin::sea::JONSWAP_BAND.0 * wp,
        cranetwin::sea::JONSWAP_BAND.1 * wp,
    );
    let m = 20_000;
    let dw = (hi - lo) / m as f64;
    let shape: Vec<(f64, f64)> = (0..m)
        .map(|i| {
            let w = lo + (i as f64 + 0.5) * dw;
            (w, cranetwin::sea::jonswap_shape(w, wp, 3.3))
        })
        .collect();
    let m0: f64 = shape.iter().map(|(_, s)| s * dw).sum();
    let scale = (hs / 4.0).powi(2) / m0;
    for (d, sum) in sum2.iter().enumerate() {
        let var_f: f64 = shape
            .iter()
            .map(|&(w, s)| {
                let x = table.at(w, beta)[d];
                (x.0 * x.0 + x.1 * x.1) * s * scale * dw
            })
            .sum();
        let sigma_t = (sum / n as f64).sqrt();
        let sigma_f = var_f.sqrt();
        assert!(
            sigma_f > 0.0 && (sigma_t / sigma_f - 1.0).abs() < 0.03,
            "{}: σ {sigma_t} in the time domain against {sigma_f} from the spectrum",
            cranetwin::sea::DOF_NAMES[d]
        );
    }
}

const CRANE: &str = "[scene]\nname = \"s\"\nduration_s = 30.0\n[crane]\n";

#[test]
fn still_sea_leaves_the_vessel_exactly_at_rest() {
    let still = run_text(&format!("{CRANE}[sea]\nkind = \"still\"\n"), 5.0);
    let none = run_text(CRANE, 5.0);
    for c in [
        "vessel_surge_m",
        "vessel_sway_m",
        "vessel_heave_m",
        "vessel_roll_deg",
        "vessel_pitch_deg",
        "vessel_yaw_deg",
        "wave_elevation_m",
    ] {
        assert!(
            still.column(c).expect("column").iter().all(|v| *v == 0.0),
            "{c}"
        );
    }
    assert_eq!(still.to_csv(), none.to_csv(), "a still sea is no sea");
}

#[test]
fn same_seed_same_signals_and_the_crane_feels_the_deck() {
    // the slew's lines have reliefs: in a beam sea the hull sways, and the
    // locked motor's oil alone would have to hold the boom's swing (1000 bar)
    let sea = "[actuators.slew.relief]\n[sea]\nkind = \"jonswap\"\nhs_m = 3.0\ntp_s = 8.0\ndirection_deg = 90.0\nspreading_s = 4.0\nseed = 5\nramp_s = 2.0\n";
    let a = run_text(&format!("{CRANE}{sea}"), 12.0);
    let b = run_text(&format!("{CRANE}{sea}"), 12.0);
    assert_eq!(a.to_csv(), b.to_csv());
    let still = run_text(CRANE, 12.0);
    let spread = |s: &Signals, c: &str| {
        let v = s.column(c).expect("column");
        let v = &v[600..];
        v.iter().copied().fold(f64::MIN, f64::max) - v.iter().copied().fold(f64::MAX, f64::min)
    };
    assert!(spread(&a, "vessel_roll_deg") > 0.3, "the vessel rolls");
    assert!(
        spread(&a, "tool_z_m") > 0.2,
        "the tool point moves with the deck"
    );
    // the main cylinders' load changes as the deck rolls and accelerates
    let (moving, calm) = (spread(&a, "main_f"), spread(&still, "main_f"));
    assert!(
        moving > 10.0 * calm + 1e4,
        "the boom's load varies: {moving} N vs {calm} N in still water"
    );
}

#[test]
fn a_sea_without_ramp_in_starts_the_crane_on_the_moving_deck() {
    // regression: the vessel must start at the sea's pose at t = 0, not at rest
    // (a jump of the kinematic vessel at step 1 tore the rapier crane's joints
    // apart). The crane starts at rest relative to the deck. The slew has port
    // reliefs: its lines start empty and the ~10° roll of this sea drives the
    // locked motor past 4× the supply pressure (1000 bar at 1.76 s) without them.
    let text = format!(
        "{CRANE}[actuators.slew.relief]\n[sea]\nkind = \"regular\"\nheight_m = 4.0\nperiod_s = 9.0\nphase_deg = 90.0\ndirection_deg = 60.0\nramp_s = 0.0\n"
    );
    let s = run_text(&text, 2.0);
    assert_eq!(s.len(), 201, "ran to the end without diverging");
    let roll = s.column("vessel_roll_deg").expect("column");
    assert!(
        roll[0].abs() > 0.1,
        "the vessel is already rolled at t = 0: {}",
        roll[0]
    );
    let x = s.column("main_x").expect("column");
    assert!(
        x.iter().all(|x| x.abs() < 0.01),
        "the boom stays on its end stop"
    );
}
