//! Property-based fuzzing (proptest, a bounded number of cases so CI stays
//! fast): scene text mutated at random never panics the compiler or makes it
//! hang, and every model it accepts has only values in their documented
//! bounds; arbitrary `CommandMsg` bytes are accepted exactly when an
//! independent reading of docs/ipc.md says they are valid; replay logs of
//! random text never panic the parser.

use std::path::Path;
use std::time::{Duration, Instant};

use cranetwin::ipc::{CommandMsg, LAYOUT_VERSION, ValveCommandMsg, validate};
use proptest::prelude::*;

const BASE: &str = include_str!("../scenes/default.toml");
const BENCH: &str = include_str!("../scenes/thesis_test1.toml");

/// Numbers a hostile user would type.
fn nasty_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e-320".to_string()),
        Just("9999999999999".to_string()),
        Just("[1.0, 2.0, 3.0, 4.0]".to_string()),
        Just("\"text\"".to_string()),
        any::<f64>().prop_map(|v| format!("{v:e}")),
        any::<i64>().prop_map(|v| v.to_string()),
    ]
}

/// Replaces the `k`-th number-looking token of `text` by `with`.
fn replace_nth_number(text: &str, k: usize, with: &str) -> String {
    let bytes = text.as_bytes();
    let mut starts = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let prev = if i == 0 { b' ' } else { bytes[i - 1] };
        if (c.is_ascii_digit() || c == b'-') && matches!(prev, b' ' | b'[' | b',' | b'=') {
            let mut j = i + 1;
            while j < bytes.len()
                && (bytes[j].is_ascii_alphanumeric() || b".-+".contains(&bytes[j]))
            {
                j += 1;
            }
            starts.push((i, j));
            i = j;
        } else {
            i += 1;
        }
    }
    if starts.is_empty() {
        return text.to_string();
    }
    let (a, b) = starts[k % starts.len()];
    format!("{}{}{}", &text[..a], with, &text[b..])
}

fn compiles_safely(text: &str) {
    let started = Instant::now();
    let result = cranetwin::scene::load_str(text, Path::new("fuzz.toml"));
    assert!(
        started.elapsed() < Duration::from_secs(2),
        "compiling took {:?}",
        started.elapsed()
    );
    if let Ok(model) = result {
        // an accepted model is a sane one
        assert!(model.duration_s > 0.0 && model.duration_s <= 1.0e6);
        assert!(model.solver.substeps >= 1 && model.solver.substeps <= 1000);
        assert!(model.hpu.supply_pressure_pa.is_finite());
        assert!(!model.signals.is_empty());
        // and no value in it is NaN (a key that failed its check is replaced
        // by a safe stand-in, never carried through)
        let every_value = format!("{model:?}");
        assert!(!every_value.contains("NaN"), "a NaN in an accepted model");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    #[test]
    fn mutated_numbers_never_panic_or_hang(k in 0usize..400, with in nasty_number(), bench in any::<bool>()) {
        let base = if bench { BENCH } else { BASE };
        compiles_safely(&replace_nth_number(base, k, &with));
    }

    #[test]
    fn mutated_bytes_never_panic_or_hang(at in 0usize..2000, bytes in proptest::collection::vec(any::<u8>(), 0..8)) {
        let base = BASE.as_bytes();
        let at = at.min(base.len());
        let mut text = base[..at].to_vec();
        text.extend_from_slice(&bytes);
        text.extend_from_slice(&base[at..]);
        if let Ok(text) = String::from_utf8(text) {
            compiles_safely(&text);
        }
    }

    #[test]
    fn command_bytes_are_accepted_exactly_when_valid(words in proptest::collection::vec(any::<u64>(), 11)) {
        // 88 bytes of CommandMsg, read field by field as the layout says
        let w = |i: usize| words[i];
        let valve = |i: usize| ValveCommandMsg {
            command: f64::from_bits(w(3 + 2 * i)),
            enabled: (w(4 + 2 * i) & 0xffff_ffff) as u32,
            reserved: (w(4 + 2 * i) >> 32) as u32,
        };
        // bias half the cases towards a valid version and valid values
        let version = if w(0) & 1 == 0 { LAYOUT_VERSION } else { (w(0) >> 32) as u32 };
        let mut msg = CommandMsg {
            layout_version: version,
            steps: (w(1) & 0xffff) as u32,
            sequence: w(1),
            sender_time_ns: w(2),
            valves: std::array::from_fn(valve),
        };
        if w(2) & 1 == 0 {
            for (i, v) in msg.valves.iter_mut().enumerate() {
                v.command = ((w(3 + 2 * i) % 2001) as f64 - 1000.0) / 1000.0;
                v.enabled = (w(4 + 2 * i) & 1) as u32;
            }
        }
        let valid = msg.layout_version == LAYOUT_VERSION
            && msg.valves.iter().all(|v| {
                v.command.is_finite() && (-1.0..=1.0).contains(&v.command) && v.enabled <= 1
            });
        prop_assert_eq!(validate(&msg).is_ok(), valid);
    }

    #[test]
    fn replay_logs_of_any_text_never_panic(text in "[ -~\\n]{0,300}") {
        let names = ["main", "knuckle", "slew"].map(String::from).to_vec();
        let _ = cranetwin::sim::commands::ReplayLog::parse(&text, names.clone());
        let _ = cranetwin::sim::commands::ReplayLog::parse(
            &format!("step,main,knuckle,slew\n{text}"),
            names,
        );
    }
}

/// A state file of the default scene after 50 steps, and its model.
fn state_file() -> &'static (cranetwin::model::Model, Vec<u8>) {
    static STATE: std::sync::OnceLock<(cranetwin::model::Model, Vec<u8>)> =
        std::sync::OnceLock::new();
    STATE.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let model = cranetwin::scene::load(&path).expect("scene");
        let mut s = cranetwin::sim::crane::Stepper::new(std::sync::Arc::new(model.clone()))
            .expect("stepper");
        for _ in 0..50 {
            s.step(&mut cranetwin::sim::crane::StepIo::default())
                .expect("step");
        }
        let bytes = s
            .snapshot()
            .expect("snapshot")
            .to_bytes(&model)
            .expect("bytes");
        (model, bytes)
    })
}

/// A sweep's description and one sealed case file of it (as JSON text).
fn case_file() -> (cranetwin::sweep::SweepManifest, String) {
    let manifest: cranetwin::sweep::SweepManifest = serde_json::from_str(
        r#"{"version": 2, "name": "s", "description": "", "fingerprint": "f0",
            "axes": ["sea.hs_m"], "metrics": ["max_chamber_pressure_bar", "slack_events"],
            "limits": {"max_chamber_pressure_bar": {"Max": 300.0}},
            "cases": {"c1": {"sea.hs_m": "1.5"}}}"#,
    )
    .expect("manifest");
    let r: cranetwin::sweep::CaseResult = serde_json::from_str(
        r#"{"version": 2, "sweep": "s", "fingerprint": "f0", "id": "c1",
            "params": {"sea.hs_m": "1.5"}, "status": "pass", "limiting": "max_chamber_pressure_bar",
            "utilisation": "0.9", "metrics": {"max_chamber_pressure_bar": "270", "slack_events": "0"},
            "message": ""}"#,
    )
    .expect("case");
    let r = r.seal();
    r.check(&manifest, "c1").expect("the honest file passes");
    (manifest, serde_json::to_string_pretty(&r).expect("json"))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    /// A state file with bytes overwritten, cut or appended never panics the
    /// reader, and is accepted only if nothing changed (the checksum).
    #[test]
    fn damaged_state_files_are_refused_never_misread(
        at in 0usize..1_000_000,
        bytes in proptest::collection::vec(any::<u8>(), 0..8),
        cut in proptest::option::of(0usize..1_000_000),
        append in proptest::collection::vec(any::<u8>(), 0..4),
    ) {
        let (model, clean) = state_file();
        let mut b = clean.clone();
        let at = at % b.len();
        for (k, x) in bytes.iter().enumerate() {
            if let Some(slot) = b.get_mut(at + k) {
                *slot = *x;
            }
        }
        if let Some(c) = cut {
            b.truncate(c % (clean.len() + 1));
        }
        b.extend_from_slice(&append);
        let read = cranetwin::sim::crane::Snapshot::from_bytes(&b, model);
        prop_assert_eq!(read.is_ok(), b == *clean);
    }

    /// Arbitrary bytes behind a valid head are refused, never a panic or a
    /// huge allocation.
    #[test]
    fn arbitrary_state_bodies_are_refused(body in proptest::collection::vec(any::<u8>(), 0..600)) {
        let (model, clean) = state_file();
        let mut b = clean[..20].to_vec();
        b.extend_from_slice(&body);
        prop_assert!(cranetwin::sim::crane::Snapshot::from_bytes(&b, model).is_err());
    }

    /// A case file with its text changed anywhere is either not a case
    /// result or refused by the check — unless the change left its meaning
    /// (whitespace): it is never counted with other values.
    #[test]
    fn changed_case_files_are_refused_or_unchanged(
        at in 0usize..100_000,
        with in "[ -~]{0,6}",
        delete in 0usize..6,
    ) {
        let (manifest, text) = case_file();
        let original: cranetwin::sweep::CaseResult = serde_json::from_str(&text).expect("json");
        let mut chars: Vec<char> = text.chars().collect();
        let at = at % chars.len();
        let end = (at + delete).min(chars.len());
        chars.splice(at..end, with.chars());
        let changed: String = chars.into_iter().collect();
        if let Ok(r) = serde_json::from_str::<cranetwin::sweep::CaseResult>(&changed)
            && r.check(&manifest, "c1").is_ok()
        {
            prop_assert_eq!(r, original);
        }
    }
}
