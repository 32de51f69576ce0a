//! Bad scene files are rejected with a message naming the field.

use weirsph::{Error, Scene, Simulation};

fn tank_text() -> String {
    include_str!("../examples/scenes/tank.toml").to_string()
}

fn field_of(text: &str) -> (String, String) {
    match Scene::from_toml_str(text) {
        Err(Error::Scene { field, reason }) => (field, reason),
        other => panic!("expected a scene error, got {other:?}"),
    }
}

#[test]
fn unknown_fields_are_named() {
    let (f, r) = field_of(&tank_text().replace("cfl = 0.8", "cfl = 0.8\nclf = 0.9"));
    assert_eq!(f, "clf", "{r}");
}

#[test]
fn invalid_values_are_named_with_a_reason() {
    let cases = [
        (
            "h_over_dx = 40.0",
            "h_over_dx = 0.0",
            "resolution.h_over_dx",
        ),
        ("cfl = 0.8", "cfl = -1.0", "scheme.cfl"),
        ("g = 9.81", "g = nan", "physics.g"),
        ("t_star_end = 100.0", "t_star_end = -5.0", "time.t_star_end"),
        (
            "x = [0.0, 1.0]\nz = [0.0, 0.5]",
            "x = [1.0, 0.0]\nz = [0.0, 0.5]",
            "fluid[0].x",
        ),
    ];
    for (from, to, field) in cases {
        let text = tank_text().replacen(from, to, 1);
        assert_ne!(text, tank_text(), "pattern {from} not found");
        let (f, r) = field_of(&text);
        assert_eq!(f, field, "{r}");
        assert!(!r.is_empty());
    }
}

#[test]
fn syntax_errors_and_missing_sections_are_reported() {
    let (_, r) = field_of("name = \"x\"\n[resolution\n");
    assert!(!r.is_empty());
    let (f, _) = field_of(&tank_text().replace("[time]\nt_star_end = 100.0", "[time]"));
    assert_eq!(f, "time");
    assert!(matches!(
        Scene::load("/no/such/file.toml"),
        Err(Error::Io(_))
    ));
}

#[test]
fn fluid_entirely_inside_walls_is_rejected() {
    let text = tank_text().replacen(
        "x = [0.0, 1.0]\nz = [0.0, 0.5]",
        "x = [-0.9, -0.5]\nz = [-0.9, -0.5]",
        1,
    );
    let s = Scene::from_toml_str(&text).unwrap();
    assert!(matches!(Simulation::new(s), Err(Error::Scene { .. })));
}
