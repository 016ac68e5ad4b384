//! The scenario files in `assets/scenes/` load, validate and agree with the built-in scenes.
//! Regenerate them with `cargo test -p climb-sim --test scene_files -- --ignored`.

use climb_sim::{Scene, SceneSpec};

fn builtin() -> Vec<(&'static str, SceneSpec)> {
    vec![
        ("slope", Scene::slope()),
        ("hexagonal_column", Scene::hexagonal_column()),
        ("flat", Scene::flat_ground(1.25)),
        ("ceiling", Scene::ceiling(1.0, 1.0)),
    ]
}

fn path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/scenes")
        .join(format!("{name}.json"))
}

#[test]
#[ignore = "writes assets/scenes/*.json"]
fn write_scene_files() {
    for (name, spec) in builtin() {
        let scene = Scene::try_from_spec(spec).unwrap();
        std::fs::write(path(name), scene.to_json() + "\n").unwrap();
    }
}

#[test]
fn scene_files_match_the_builtin_scenes() {
    for (name, spec) in builtin() {
        let from_file = Scene::from_json_file(path(name)).unwrap();
        let built = Scene::try_from_spec(spec).unwrap();
        assert_eq!(from_file.panels.len(), built.panels.len(), "{name}");
        for (a, b) in from_file.panels.iter().zip(&built.panels) {
            assert!((a.p_WP - b.p_WP).amax() < 1e-12, "{name}: {}", a.name);
            assert!((a.R_WP - b.R_WP).amax() < 1e-12, "{name}: {}", a.name);
        }
        assert_eq!(from_file.spec.initial, built.spec.initial, "{name}");
        assert_eq!(
            from_file.spec.default_foot, built.spec.default_foot,
            "{name}"
        );
    }
}

#[test]
fn missing_scene_file_is_a_typed_error() {
    assert!(matches!(
        Scene::from_json_file(path("does_not_exist")),
        Err(climb_sim::SimError::SceneParse { .. })
    ));
    // Any path type; the error names the path as given.
    let missing = "no/such/dir/scene.json";
    let e = Scene::from_json_file(missing).unwrap_err();
    assert!(
        matches!(&e, climb_sim::SimError::SceneParse { source_name, .. } if source_name == missing),
        "{e:?}"
    );
    assert!(e.to_string().contains(missing), "{e}");
    let p = path("slope");
    let by_str = Scene::from_json_file(p.to_str().unwrap()).unwrap();
    let by_string = Scene::from_json_file(p.display().to_string()).unwrap();
    let by_path_buf = Scene::from_json_file(p).unwrap();
    assert_eq!(by_str.spec, by_string.spec);
    assert_eq!(by_str.spec, by_path_buf.spec);
}
