//! The command line's own documentation: `cosim --help` lists every subcommand with a
//! description of its own, and each subcommand's help ends with examples that use it.

const SUBCOMMANDS: [&str; 8] = [
    "run", "sweep", "margin", "compare", "merge", "verify", "inspect", "bench",
];

/// `cosim ARGS` (a help page), which must succeed.
fn help(args: &[&str]) -> String {
    crate::common::cosim_ok(args)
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

#[test]
fn the_registry_is_what_help_and_the_docs_list() {
    let run = help(&["run", "--help"]);
    let docs = std::fs::read_to_string(crate::common::root().join("docs/controllers.md")).unwrap();
    for law in cosim::control::laws::all() {
        assert!(
            run.contains(law.name) && run.contains(law.summary),
            "`cosim run --help` does not list {}:\n{run}",
            law.name
        );
        let row = docs
            .lines()
            .find(|l| l.starts_with(&format!("| `{}`", law.name)))
            .unwrap_or_else(|| panic!("docs/controllers.md has no table row for {}", law.name));
        for p in &law.params {
            assert!(
                row.contains(&format!("`{}`", p.name)),
                "docs/controllers.md's row for {} does not name its parameter {}",
                law.name,
                p.name
            );
        }
    }
    // Study parameters: `cosim sweep --list` is the registry, a law's own ones included.
    let list = help(&["sweep", "--list"]);
    for p in cosim::study::parameters::PARAMETERS {
        assert!(list.contains(p.name), "sweep --list lacks {}", p.name);
    }
    assert!(list.contains("controller.kp_ctrl"), "{list}");
}
