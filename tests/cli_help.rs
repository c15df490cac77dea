//! The command line's own documentation: `cosim --help` lists every subcommand with a
//! description of its own, and each subcommand's help ends with examples that use it.

use std::process::Command;

const SUBCOMMANDS: [&str; 8] = [
    "run", "sweep", "margin", "compare", "merge", "verify", "inspect", "bench",
];

fn help(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?}");
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn every_subcommand_has_its_own_description_and_examples() {
    let top = help(&["--help"]);
    let mut descriptions = Vec::new();
    for sub in SUBCOMMANDS {
        let line = top
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{sub} ")))
            .unwrap_or_else(|| panic!("`cosim --help` does not list {sub}:\n{top}"));
        let d = line.trim_start()[sub.len()..].trim().to_string();
        assert!(d.len() > 20, "{sub}: {d:?}");
        descriptions.push(d);
    }
    for (i, d) in descriptions.iter().enumerate() {
        for e in &descriptions[i + 1..] {
            assert!(
                !d.contains(e.as_str()) && !e.contains(d.as_str()),
                "{d} / {e}"
            );
        }
    }
    for sub in SUBCOMMANDS {
        let h = help(&[sub, "--help"]);
        let ex = h
            .split("Examples:")
            .nth(1)
            .unwrap_or_else(|| panic!("`cosim {sub} --help` has no examples:\n{h}"));
        let uses: Vec<&str> = ex
            .lines()
            .map(str::trim)
            .filter(|l| l.starts_with("cosim"))
            .collect();
        assert!(!uses.is_empty(), "{sub}: {ex}");
        // Each example is this subcommand (plain `cosim` is `cosim run`; merge's shows the
        // sweeps that make its shards first).
        assert!(
            uses.iter().any(|l| l.starts_with(&format!("cosim {sub}"))),
            "{sub}: {uses:?}"
        );
    }
}
