//! A prescribed displacement with free components in scene files: TOML has no null, so a free
//! component is written `"free"` (JSON also accepts `null`).
use mamma_mechanics::BoundaryCondition;

fn parse(text: &str) -> Result<BoundaryCondition, String> {
    toml::from_str::<BoundaryCondition>(text).map_err(|e| e.to_string())
}

#[test]
fn free_components_parse_and_round_trip() {
    let bc = parse("type = \"displacement\"\nfaces = \"x_max\"\nvalue = [-0.03, \"free\", 0]\n")
        .unwrap();
    assert_eq!(
        bc,
        BoundaryCondition::Displacement {
            faces: "x_max".into(),
            value: [Some(-0.03), None, Some(0.0)],
        }
    );
    // TOML and JSON round trips
    let t = toml::to_string(&bc).unwrap();
    assert!(t.contains("\"free\""), "{t}");
    assert_eq!(parse(&t).unwrap(), bc);
    let j = serde_json::to_string(&bc).unwrap();
    assert_eq!(serde_json::from_str::<BoundaryCondition>(&j).unwrap(), bc);
    // JSON null is free as well (state files written before "free" existed)
    let old = r#"{"type":"displacement","faces":"x_max","value":[-0.03,null,null]}"#;
    assert_eq!(
        serde_json::from_str::<BoundaryCondition>(old).unwrap(),
        BoundaryCondition::Displacement {
            faces: "x_max".into(),
            value: [Some(-0.03), None, None],
        }
    );
}

#[test]
fn bad_components_are_errors_that_say_what_is_expected() {
    for (value, expect) in [
        ("[-0.03, \"fre\", 0]", "expected a number [m] or \"free\""),
        ("[-0.03, 0]", "3 components"),
        ("[-0.03, 0, 0, 0]", "3 components"),
        ("[true, 0, 0]", "expected a number [m] or \"free\""),
    ] {
        let e = parse(&format!(
            "type = \"displacement\"\nfaces = \"x_max\"\nvalue = {value}\n"
        ))
        .unwrap_err();
        println!("{value}: {e}");
        assert!(e.contains(expect), "{value}: {e}");
    }
}
