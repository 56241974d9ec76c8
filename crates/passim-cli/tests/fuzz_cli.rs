//! Fuzzing of `passim dynamics`' arguments: whatever the argument vector, the binary
//! never panics and never dies on a signal; it either prints finite JSON (exit 0) or
//! one `error:` line (exit 2). Spawning the binary is slow, so 2 × 32 cases run; failures
//! are kept by proptest in `fuzz_cli.proptest-regressions`.

use std::process::Command;

use proptest::prelude::*;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_passim");

/// A number as a user might type it, or something that is not one.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-10.0f64..10.0).prop_map(|x| x.to_string()),
        1 => (-310i32..310).prop_map(|e| format!("1e{e}")),
        1 => (-310i32..310).prop_map(|e| format!("-3.5e{e}")),
        1 => prop_oneof![
            Just("nan"), Just("NaN"), Just("inf"), Just("-inf"), Just("infinity"), Just("0"), Just("-0"),
            Just("1e400"), Just("-1e400"), Just(""), Just(" "), Just("x"), Just("1,5"), Just("0x10"),
            Just("1_000"), Just("+2"), Just(".5"), Just("5."), Just("1e"), Just("--"),
        ]
        .prop_map(String::from),
        1 => "\\PC{0,6}",
    ]
}

fn list(max: usize) -> impl Strategy<Value = String> {
    prop::collection::vec(number(), 0..max).prop_map(|v| v.join(","))
}

fn param() -> impl Strategy<Value = String> {
    let name = prop_oneof![
        8 => prop_oneof![
            Just("m_p"), Just("m_1"), Just("m_2"), Just("I_p"), Just("I_1"), Just("I_2"), Just("I_2a"),
            Just("r"), Just("D"), Just("l1"), Just("l2"), Just("g"),
        ]
        .prop_map(String::from),
        1 => "[a-zA-Z_0-9]{0,5}",
    ];
    prop_oneof![
        6 => (name, number()).prop_map(|(n, v)| format!("{n}={v}")),
        1 => "\\PC{0,10}",
    ]
}

/// An argument vector for `dynamics`: mostly well-formed options with random values,
/// sometimes missing, repeated, split or garbled.
fn arguments() -> impl Strategy<Value = Vec<String>> {
    let arg = prop_oneof![
        3 => list(7).prop_map(|l| format!("--q={l}")),
        3 => list(6).prop_map(|l| format!("--v={l}")),
        2 => list(6).prop_map(|l| format!("--tau={l}")),
        2 => param().prop_map(|p| format!("--param={p}")),
        1 => prop_oneof![Just("paper"), Just("rigid"), Just("flat"), Just(""), Just("PAPER")]
            .prop_map(|m| format!("--model={m}")),
        1 => prop_oneof![Just("--q"), Just("--v"), Just("--tau"), Just("--param"), Just("--model"), Just("--"), Just("-x")]
            .prop_map(String::from),
        1 => "\\PC{0,12}",
    ];
    prop::collection::vec(arg, 0..8)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn dynamics_never_panics(args in arguments()) {
        let out = Command::new(BIN).arg("dynamics").args(&args).output().expect("the binary runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        prop_assert!(code.is_some(), "killed by a signal: {args:?}: {stderr}");
        prop_assert!(code != Some(101) && !stderr.contains("panicked"), "panic: {args:?}: {stderr}");
        match code {
            Some(0) => {
                let v: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
                for key in ["M", "C", "G", "S", "D", "F", "N", "vdot"] {
                    let text = v[key].to_string();
                    prop_assert!(v.get(key).is_some(), "no {key}: {args:?}");
                    prop_assert!(!text.contains("null"), "non-finite {key}: {args:?}: {text}");
                }
            }
            Some(2) => prop_assert!(stderr.starts_with("error: "), "{args:?}: {stderr}"),
            other => prop_assert!(false, "exit code {other:?}: {args:?}: {stderr}"),
        }
    }

    /// Well-formed vectors of random (possibly overflowing) numbers and parameters: the
    /// errors here are all passim's own, so they are one line.
    #[test]
    fn dynamics_with_well_formed_options_prints_json_or_one_error_line(
        q in prop::collection::vec(number(), 5),
        v in prop::collection::vec(number(), 4),
        tau in prop::collection::vec(number(), 4),
        params in prop::collection::vec(param(), 0..3),
        rigid in any::<bool>(),
    ) {
        let mut args = vec![
            "dynamics".to_string(),
            format!("--model={}", if rigid { "rigid" } else { "paper" }),
            format!("--q={}", q.join(",")),
            format!("--v={}", v.join(",")),
            format!("--tau={}", tau.join(",")),
        ];
        args.extend(params.iter().map(|p| format!("--param={p}")));
        let out = Command::new(BIN).args(&args).output().expect("the binary runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        match out.status.code() {
            Some(0) => {
                let v: Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
                prop_assert!(!v.to_string().contains("null"), "non-finite output: {args:?}");
            }
            Some(2) => {
                prop_assert!(stderr.starts_with("error: "), "{args:?}: {stderr}");
                prop_assert_eq!(stderr.trim_end().lines().count(), 1, "{:?}: {}", args, stderr);
            }
            other => prop_assert!(false, "exit code {other:?}: {args:?}: {stderr}"),
        }
    }
}
