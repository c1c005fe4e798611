//! `--help` of the binary and of every subcommand: exit code 0, and the units are stated.

use crate::common::mamma;

/// Every subcommand of the binary.
const COMMANDS: [&str; 10] = [
    "run",
    "unload",
    "demo",
    "mammogram",
    "track",
    "locate",
    "compare",
    "render",
    "fit",
    "convert",
];

#[test]
fn help_of_every_command_states_the_units() {
    for cmd in std::iter::once("").chain(COMMANDS) {
        let mut args: Vec<&str> = if cmd.is_empty() { vec![] } else { vec![cmd] };
        args.push("--help");
        let r = mamma(&args);
        r.success();
        let text = &r.stdout;
        let units = ["[m]", "SI", "metres"];
        assert!(
            units.iter().any(|u| text.contains(u)),
            "`mamma {cmd} --help` does not state the units:\n{text}"
        );
        println!(
            "mamma {cmd} --help: {} lines, units: {}",
            text.lines().count(),
            units
                .iter()
                .filter(|u| text.contains(*u))
                .copied()
                .collect::<Vec<_>>()
                .join(", ")
        );
        if !cmd.is_empty() {
            assert!(text.contains(&format!("Usage: mamma {cmd}")), "{text}");
        }
    }
    // the top level lists every command
    let r = mamma(&["--help"]);
    for cmd in COMMANDS {
        assert!(r.stdout.contains(cmd));
    }
    let v = mamma(&["--version"]);
    v.success();
    assert!(v.stdout.starts_with("mamma "), "{}", v.stdout);
}
