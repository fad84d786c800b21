//! Guarantees the sea is what the scene asks for: the synthesised JONSWAP
//! elevation has the target Hs and Tp, a still sea leaves the vessel exactly
//! at rest, a regular wave moves the vessel at its period with the RAO's
//! amplitude and phase, the same seed gives the same sea, and the crane feels
//! the moving deck.

use std::f64::consts::TAU;

use cranetwin::app::{RunRequest, run};
use cranetwin::sea::{DofResponse, G, JonswapParams, SeaModel, VesselResponse, WaveField};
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

#[test]
fn regular_wave_moves_the_vessel_with_the_rao_amplitude_and_phase() {
    let (h, t, beta) = (2.0, 9.0, 60f64.to_radians());
    let response = VesselResponse::default();
    let sea = SeaModel::new(WaveField::regular(h, t, beta, 0.0), response, 0.0);
    let w = TAU / t;
    let k = w * w / G;
    // the expected complex responses, written out independently of the model's code
    let sinc = |x: f64| if x.abs() < 1e-12 { 1.0 } else { x.sin() / x };
    let att = sinc(k * 90.0 * beta.cos().abs() / 2.0) * sinc(k * 20.0 * beta.sin().abs() / 2.0);
    let h_of = |d: DofResponse| {
        let r = w * d.natural_period_s / TAU;
        let (re, im) = (1.0 - r * r, 2.0 * d.damping_ratio * r);
        (1.0 / (re * re + im * im).sqrt(), -im.atan2(re))
    };
    let a = h / 2.0 * att;
    let expected = [
        (a * h_of(response.heave).0, h_of(response.heave).1),
        (
            a * k * beta.sin() * h_of(response.roll).0,
            std::f64::consts::FRAC_PI_2 + h_of(response.roll).1,
        ),
        (
            a * k * beta.cos() * h_of(response.pitch).0,
            -std::f64::consts::FRAC_PI_2 + h_of(response.pitch).1,
        ),
    ];
    // measure amplitude and phase at the wave frequency over 20 periods
    let dt = 0.01;
    let n = (20.0 * t / dt) as usize;
    let (mut c, mut s) = ([0.0; 3], [0.0; 3]);
    for i in 0..n {
        let time = i as f64 * dt;
        let m = sea.vessel_motion(time);
        for (d, v) in [m.heave_m, m.roll_rad, m.pitch_rad].into_iter().enumerate() {
            c[d] += v * (w * time).cos() * dt;
            s[d] += v * (w * time).sin() * dt;
        }
    }
    let span = n as f64 * dt;
    for d in 0..3 {
        // x(t) = A cos(−ωt + φ) = A cos(ωt − φ): cos-part A cos φ, sin-part A sin φ
        let (ac, as_) = (2.0 * c[d] / span, 2.0 * s[d] / span);
        let amp = ac.hypot(as_);
        let phase = as_.atan2(ac);
        let (ea, ep) = expected[d];
        assert!(
            (amp - ea).abs() < 1e-3 * ea.max(1e-6),
            "dof {d}: amplitude {amp} vs {ea}"
        );
        let dp = (phase - ep + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
        assert!(dp.abs() < 1e-3, "dof {d}: phase {phase} vs {ep}");
    }
    // in the time domain too: heave at any instant, a quarter period apart
    // included, is A cos(ωt − φ) of the independent response
    let (ea, ep) = expected[0];
    for time in [100.0, 100.0 + t / 4.0, 100.0 + t / 2.0, 137.3] {
        let h = sea.vessel_motion(time).heave_m;
        let want = ea * (w * time - ep).cos();
        assert!(
            (h - want).abs() < 2e-3 * ea,
            "heave({time}) = {h}, the RAO says {want}"
        );
    }
}

const CRANE: &str = "[scene]\nname = \"s\"\nduration_s = 30.0\n[crane]\n";

#[test]
fn still_sea_leaves_the_vessel_exactly_at_rest() {
    let still = run_text(&format!("{CRANE}[sea]\nkind = \"still\"\n"), 5.0);
    let none = run_text(CRANE, 5.0);
    for c in ["vessel_heave_m", "vessel_roll_deg", "vessel_pitch_deg"] {
        assert!(
            still.column(c).expect("column").iter().all(|v| *v == 0.0),
            "{c}"
        );
    }
    assert_eq!(still.to_csv(), none.to_csv(), "a still sea is no sea");
}

#[test]
fn same_seed_same_signals_and_the_crane_feels_the_deck() {
    let sea = "[sea]\nkind = \"jonswap\"\nhs_m = 3.0\ntp_s = 8.0\ndirection_deg = 90.0\nspreading_s = 4.0\nseed = 5\nramp_s = 2.0\n";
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
