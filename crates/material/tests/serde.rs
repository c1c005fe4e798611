//! Scene-file (de)serialisation of MaterialSpec and VolumetricPenalty.

use mamma_material::{
    Exponential, MaterialError, MaterialSpec, MooneyRivlin, NeoHookean, StrainState,
    VerondaWestmann, VolumetricPenalty, Yeoh,
};
use nalgebra::Matrix3;

#[test]
fn parses_every_law_from_toml() {
    let cases = [
        (
            "law = \"neo-hookean\"\nc1 = 426.0",
            MaterialSpec::NeoHookean { c1: 426.0 },
        ),
        (
            "law = \"mooney-rivlin\"\nc1 = 300.0\nc2 = 126.0",
            MaterialSpec::MooneyRivlin {
                c1: 300.0,
                c2: 126.0,
            },
        ),
        (
            "law = \"yeoh\"\nc1 = 426.0\nc2 = 120.0\nc3 = 15.0",
            MaterialSpec::Yeoh {
                c1: 426.0,
                c2: 120.0,
                c3: 15.0,
            },
        ),
        (
            "law = \"veronda-westmann\"\nc1 = 150.0\nc2 = 3.0",
            MaterialSpec::VerondaWestmann { c1: 150.0, c2: 3.0 },
        ),
        (
            "law = \"exponential\"\nc1 = 426.0\nc2 = 1.5",
            MaterialSpec::Exponential { c1: 426.0, c2: 1.5 },
        ),
        // Integers are accepted for floats.
        (
            "law = \"neo-hookean\"\nc1 = 426",
            MaterialSpec::NeoHookean { c1: 426.0 },
        ),
    ];
    let k = StrainState::from_deformation_gradient(&Matrix3::new(
        1.1, 0.2, 0.0, 0.0, 0.9, 0.1, 0.0, 0.0, 1.05,
    ))
    .unwrap();
    for (text, expect) in cases {
        let spec: MaterialSpec = toml::from_str(text).unwrap_or_else(|e| panic!("{text}: {e}"));
        assert_eq!(spec, expect);
        let law = spec.build().unwrap();
        assert_eq!(law.name(), spec.name());
        assert!(law.energy(&k) > 0.0);
        // Round trips.
        let back: MaterialSpec = toml::from_str(&toml::to_string(&spec).unwrap()).unwrap();
        assert_eq!(back, spec);
        let back: MaterialSpec =
            serde_json::from_str(&serde_json::to_string(&spec).unwrap()).unwrap();
        assert_eq!(back, spec);
    }
    println!(
        "{}",
        toml::to_string(&MaterialSpec::NeoHookean { c1: 426.0 }).unwrap()
    );
}

#[test]
fn spec_is_a_table_inside_a_scene() {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Scene {
        material: MaterialSpec,
        volumetric: VolumetricPenalty,
    }
    let scene: Scene = toml::from_str(
        "[material]\nlaw = \"neo-hookean\"\nc1 = 426.0\n\n[volumetric]\nform = \"simo-taylor\"\nkappa = 42600.0\n",
    )
    .unwrap();
    assert_eq!(scene.material, MaterialSpec::NeoHookean { c1: 426.0 });
    assert_eq!(
        scene.volumetric,
        VolumetricPenalty::SimoTaylor { kappa: 42600.0 }
    );
}

fn toml_err<T: serde::de::DeserializeOwned + std::fmt::Debug>(text: &str) -> String {
    let e = toml::from_str::<T>(text).expect_err(text).to_string();
    println!("{text:?} -> {}", e.lines().last().unwrap_or(""));
    e
}

#[test]
fn rejects_unknown_field_unknown_law_wrong_type_missing_field() {
    // Unknown field (a typo), also in a law with all fields present.
    let e = toml_err::<MaterialSpec>("law = \"neo-hookean\"\nc1 = 426.0\nc3 = 1.0");
    assert!(e.contains("unknown field") && e.contains("c3"), "{e}");
    let e = toml_err::<MaterialSpec>("law = \"mooney-rivlin\"\nc1 = 1.0\nc2 = 1.0\nkappa = 1.0");
    assert!(e.contains("unknown field") && e.contains("kappa"), "{e}");
    // Unknown law, and the tag written with the Rust name instead of kebab-case.
    let e = toml_err::<MaterialSpec>("law = \"ogden\"\nc1 = 1.0");
    assert!(e.contains("unknown variant") && e.contains("ogden"), "{e}");
    let e = toml_err::<MaterialSpec>("law = \"NeoHookean\"\nc1 = 1.0");
    assert!(e.contains("unknown variant"), "{e}");
    // Wrong type.
    let e = toml_err::<MaterialSpec>("law = \"neo-hookean\"\nc1 = \"426\"");
    assert!(e.contains("invalid type"), "{e}");
    let e = toml_err::<MaterialSpec>("law = \"neo-hookean\"\nc1 = [426.0]");
    assert!(e.contains("invalid type"), "{e}");
    // Missing parameter, missing tag.
    let e = toml_err::<MaterialSpec>("law = \"yeoh\"\nc1 = 1.0\nc2 = 1.0");
    assert!(e.contains("missing field") && e.contains("c3"), "{e}");
    let e = toml_err::<MaterialSpec>("c1 = 1.0");
    assert!(e.contains("missing field") && e.contains("law"), "{e}");
    // The same through JSON.
    assert!(
        serde_json::from_str::<MaterialSpec>(r#"{"law":"neo-hookean","c1":1.0,"c9":2}"#).is_err()
    );
}

#[test]
fn build_validates() {
    let spec: MaterialSpec = toml::from_str("law = \"neo-hookean\"\nc1 = -426.0").unwrap();
    assert!(matches!(
        spec.build(),
        Err(MaterialError::InvalidParameter {
            law: "neo-hookean",
            name: "c1",
            ..
        })
    ));
    let spec: MaterialSpec =
        toml::from_str("law = \"yeoh\"\nc1 = 1.0\nc2 = -1.0\nc3 = 0.0").unwrap();
    assert!(matches!(
        spec.build(),
        Err(MaterialError::InvalidParameter { name: "c2", .. })
    ));
    let spec: MaterialSpec = toml::from_str("law = \"exponential\"\nc1 = 1.0\nc2 = 0.0").unwrap();
    assert!(matches!(
        spec.build(),
        Err(MaterialError::InvalidParameter { name: "c2", .. })
    ));
    // nan / inf are TOML floats.
    let spec: MaterialSpec =
        toml::from_str("law = \"veronda-westmann\"\nc1 = nan\nc2 = 1.0").unwrap();
    assert!(matches!(
        spec.build(),
        Err(MaterialError::InvalidParameter { name: "c1", .. })
    ));
    let spec: MaterialSpec = toml::from_str("law = \"mooney-rivlin\"\nc1 = 1.0\nc2 = inf").unwrap();
    assert!(matches!(
        spec.build(),
        Err(MaterialError::InvalidParameter { name: "c2", .. })
    ));
}

#[test]
fn laws_convert_to_specs() {
    let specs: [MaterialSpec; 5] = [
        NeoHookean::new(1.0).unwrap().into(),
        MooneyRivlin::new(1.0, 2.0).unwrap().into(),
        Yeoh::new(1.0, 2.0, 3.0).unwrap().into(),
        VerondaWestmann::new(1.0, 2.0).unwrap().into(),
        Exponential::new(1.0, 2.0).unwrap().into(),
    ];
    for s in specs {
        let law = s.build().unwrap();
        assert_eq!(law.name(), s.name());
    }
}

#[test]
fn volumetric_penalty_serde() {
    for (text, expect) in [
        (
            "form = \"quadratic\"\nkappa = 4.26e4",
            VolumetricPenalty::Quadratic { kappa: 4.26e4 },
        ),
        (
            "form = \"log-quadratic\"\nkappa = 100.0",
            VolumetricPenalty::LogQuadratic { kappa: 100.0 },
        ),
        (
            "form = \"simo-taylor\"\nkappa = 7",
            VolumetricPenalty::SimoTaylor { kappa: 7.0 },
        ),
    ] {
        let p: VolumetricPenalty = toml::from_str(text).unwrap();
        assert_eq!(p, expect);
        let s = toml::to_string(&p).unwrap();
        assert_eq!(toml::from_str::<VolumetricPenalty>(&s).unwrap(), p);
        let s = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<VolumetricPenalty>(&s).unwrap(), p);
    }
    let e = toml_err::<VolumetricPenalty>("form = \"quadratic\"\nkappa = 1.0\nmu = 2.0");
    assert!(e.contains("unknown field") && e.contains("mu"), "{e}");
    let e = toml_err::<VolumetricPenalty>("form = \"cubic\"\nkappa = 1.0");
    assert!(e.contains("unknown variant"), "{e}");
    let e = toml_err::<VolumetricPenalty>("form = \"quadratic\"\nkappa = true");
    assert!(e.contains("invalid type"), "{e}");
    // kappa is validated during deserialisation.
    let e = toml_err::<VolumetricPenalty>("form = \"quadratic\"\nkappa = -1.0");
    assert!(e.contains("kappa") && e.contains("must be > 0"), "{e}");
    let e = toml_err::<VolumetricPenalty>("form = \"simo-taylor\"\nkappa = nan");
    assert!(e.contains("kappa") && e.contains("finite"), "{e}");
}
