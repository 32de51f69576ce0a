//! The command line as a user meets it: the built binary, its exit codes,
//! messages and progress output. Only the last test runs a (short) simulation.

use std::process::{Command, Output};

fn weirsph(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_weirsph"))
        .args(args)
        .output()
        .expect("the weirsph binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn a_bad_value_is_refused_naming_the_flag() {
    for (args, flag) in [
        (&["run", "--threads", "2.7"][..], "--threads"),
        (&["run", "--threads", "0"], "--threads"),
        (&["run", "--t-end", "-1"], "--t-end"),
        (&["validate", "weir", "--h-over-dx", "forty"], "--h-over-dx"),
        (&["bench", "--steps", "2.5"], "--steps"),
        (&["bench", "--cases", "weir40"], "--cases"),
        (&["bench", "--from", "-1"], "--from"),
        (&["bench", "--repeat", "0"], "--repeat"),
        (&["sweep", "heads", "--ladder", "10,x,40"], "--ladder"),
        (&["sweep", "envelope", "--heads", "0"], "--heads"),
        (&["sweep", "stability", "--threads", "two"], "--threads"),
    ] {
        let o = weirsph(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = stderr(&o);
        assert!(
            e.contains("invalid value") && e.contains(flag),
            "{args:?}: {e}"
        );
        assert!(stdout(&o).is_empty(), "{args:?}");
    }
}

#[test]
fn a_flag_of_another_verb_is_refused() {
    for (args, flag) in [
        (&["run", "--steady-only"][..], "--steady-only"),
        (&["fmu", "--threads", "2"], "--threads"),
        (&["bench", "--quiet"], "--quiet"),
        (
            &["validate", "tank", "--no-density-diffusion"],
            "--no-density-diffusion",
        ),
        (&["sweep", "tank", "--heads", "0.2"], "--heads"),
        (&["sweep", "domain", "--ladder", "10"], "--ladder"),
        (&["sweep", "stability", "--quiet"], "--quiet"),
    ] {
        let o = weirsph(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let e = stderr(&o);
        assert!(
            e.contains("unexpected argument") && e.contains(flag),
            "{args:?}: {e}"
        );
    }
}

#[test]
fn an_unknown_verb_or_case_is_refused() {
    for (args, word) in [
        (&["frobnicate"][..], "frobnicate"),
        (&["validate", "dam"], "dam"),
        (&["sweep", "dam"], "dam"),
    ] {
        let o = weirsph(args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(stderr(&o).contains(word), "{args:?}: {}", stderr(&o));
    }
    // No verb at all: the overview, as an error.
    let o = weirsph(&[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("Usage: weirsph <COMMAND>"));
}

#[test]
fn each_verb_lists_its_flags_in_its_help() {
    for (verb, flags) in [
        (
            &["run"][..],
            &[
                "--out",
                "--h-over-dx",
                "--t-end",
                "--cfl",
                "--no-hydrostatic-correction",
                "--no-density-diffusion",
                "--threads",
                "--quiet",
            ][..],
        ),
        (
            &["validate"],
            &[
                "--out",
                "--h-over-dx",
                "--t-end",
                "--cfl",
                "--no-hydrostatic-correction",
                "--threads",
                "--quiet",
                "weir-gate",
            ],
        ),
        (
            &["bench"],
            &["--steps", "--cases", "--threads", "--out", "--from"],
        ),
        (
            &["sweep"],
            &[
                "tank",
                "drain",
                "weir",
                "heads",
                "envelope",
                "domain",
                "stability",
            ],
        ),
        (
            &["sweep", "tank"],
            &["--ladder", "--t-end", "--threads", "--out"],
        ),
        (
            &["sweep", "heads"],
            &[
                "--heads",
                "--ladder",
                "--t-end",
                "--threads",
                "--out",
                "--quiet",
            ],
        ),
        (
            &["sweep", "envelope"],
            &[
                "--heads",
                "--ladder",
                "--t-end",
                "--steady-only",
                "--unsteady-only",
                "--threads",
                "--out",
            ],
        ),
        (
            &["sweep", "domain"],
            &["--h-over-dx", "--t-end", "--threads", "--out"],
        ),
        (
            &["sweep", "stability"],
            &["--quick", "--t-end", "--threads", "--out"],
        ),
        (&["fmu"], &["--out"]),
    ] {
        let mut args = verb.to_vec();
        args.push("--help");
        let o = weirsph(&args);
        assert_eq!(o.status.code(), Some(0), "{args:?}");
        let h = stdout(&o);
        assert!(
            h.contains(&format!("Usage: weirsph {}", verb.join(" "))),
            "{h}"
        );
        for f in flags {
            assert!(h.contains(f), "{verb:?} --help lacks {f}:\n{h}");
        }
    }
    // The help of one verb does not list another's flags.
    assert!(!stdout(&weirsph(&["fmu", "--help"])).contains("--threads"));
    assert!(!stdout(&weirsph(&["run", "--help"])).contains("--steady-only"));
    // `weirsph help <verb>` is the same text.
    assert_eq!(
        stdout(&weirsph(&["help", "bench"])),
        stdout(&weirsph(&["bench", "--help"]))
    );
}

#[test]
fn help_runs_nothing() {
    let dir = std::env::temp_dir().join(format!("weirsph-cli-help-{}", std::process::id()));
    let o = weirsph(&["run", "--out", dir.to_str().unwrap(), "--help"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(!dir.exists(), "a run was started");
}

/// `summary.json` counts the steps that built new neighbour lists: water
/// at rest (the tank) keeps its first lists, falling water (case D, its
/// nappe landing within the first 0.6 s) rebuilds them in a good part of
/// the steps, not all, and renews only some of them in others
/// (`list_partial_builds`; 84 builds and 10 partial ones in 339 steps on
/// 2026-12-24, 121 and 37 before the lists reached for the closing speed
/// of the water around rather than its speed).
#[test]
fn the_summary_counts_the_list_builds() {
    let builds = |args: &[&str], tag: &str| {
        let dir = std::env::temp_dir().join(format!("weirsph-cli-{tag}-{}", std::process::id()));
        let mut all = vec!["run"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--quiet", "--out", dir.to_str().unwrap()]);
        let o = weirsph(&all);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let get = |k: &str| v[k].as_u64().unwrap_or_else(|| panic!("{k} in {text}"));
        (get("list_builds"), get("steps"), get("list_partial_builds"))
    };
    let (b, steps, _) = builds(&["tank", "--h-over-dx", "10", "--t-end", "0.2"], "tank");
    assert!(
        b >= 1 && b * 10 <= steps,
        "tank: {b} builds in {steps} steps"
    );
    let (b, steps, partial) = builds(&["weir", "--h-over-dx", "10", "--t-end", "0.6"], "weir");
    assert!(
        b * 8 > steps && partial * 50 > steps && b + partial < steps,
        "weir: {b} builds and {partial} partial ones in {steps} steps"
    );
}

#[test]
fn progress_into_a_pipe_is_plain_lines() {
    let dir = std::env::temp_dir().join(format!("weirsph-cli-progress-{}", std::process::id()));
    let o = weirsph(&[
        "run",
        "tank",
        "--h-over-dx",
        "10",
        "--t-end",
        "0.2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(!e.contains('\r'), "{e:?}");
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("tank: ")).collect();
    assert_eq!(lines.len(), 10, "{e}");
    assert!(lines[9].contains("100.0%"), "{e}");
    let o = weirsph(&[
        "run",
        "tank",
        "--h-over-dx",
        "10",
        "--t-end",
        "0.2",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(o.status.code(), Some(0));
    assert!(!stderr(&o).contains("tank: "), "{}", stderr(&o));
}
