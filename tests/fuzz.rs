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
