//! `[resolution] h_over_dx = "auto"` with `target_cd_error`: parsing, the
//! pick from the weir's measured rating curve at the scene's head, and
//! clear scene errors.

use weirsph::scene::HOverDx;
use weirsph::{Error, Scene};

fn weir_text() -> String {
    include_str!("../examples/scenes/weir.toml").to_string()
}

fn auto(target: &str) -> String {
    let text = weir_text().replacen(
        "h_over_dx = 20.0",
        &format!("h_over_dx = \"auto\"\ntarget_cd_error = {target}"),
        1,
    );
    assert_ne!(text, weir_text());
    text
}

fn scene_error(text: &str) -> (String, String) {
    match Scene::from_toml_str(text) {
        Err(Error::Scene { field, reason }) => (field, reason),
        other => panic!("expected a scene error, got {other:?}"),
    }
}

#[test]
fn auto_picks_the_coarsest_measured_resolution_that_meets_the_target() {
    for (target, n) in [
        ("0.03", 10.0),
        ("0.0305", 10.0),
        ("0.018", 20.0),
        ("0.016", 20.0),
        ("0.015", 40.0),
    ] {
        let s = Scene::from_toml_str(&auto(target)).unwrap();
        assert_eq!(s.resolution.h_over_dx, Some(HOverDx::Auto));
        assert_eq!(s.h_over_dx(), Some(n), "target {target}");
        assert!((s.dx() - 0.52 / n).abs() < 1e-15);
        let c = s.auto_resolution().unwrap().unwrap();
        assert_eq!(c.h_over_dx, n);
        assert!(c.cd_error <= c.target_cd_error);
    }
}

#[test]
fn an_unreachable_target_is_a_scene_error_naming_the_field_and_the_best() {
    let (f, r) = scene_error(&auto("0.001"));
    assert_eq!(f, "resolution.target_cd_error");
    assert!(
        r.contains("best available is 1.35 % from H/Δx = 40 on"),
        "{r}"
    );
}

#[test]
fn the_numeric_form_is_unchanged_and_both_forms_round_trip() {
    let s = Scene::from_toml_str(&weir_text()).unwrap();
    assert_eq!(s.resolution.h_over_dx, Some(HOverDx::Value(20.0)));
    assert_eq!(s.h_over_dx(), Some(20.0));
    assert_eq!(s.auto_resolution().unwrap(), None);
    let int = Scene::from_toml_str(&weir_text().replacen("h_over_dx = 20.0", "h_over_dx = 30", 1))
        .unwrap();
    assert_eq!(int.h_over_dx(), Some(30.0));
    for s in [s, Scene::from_toml_str(&auto("0.03")).unwrap()] {
        let back = Scene::from_toml_str(&s.to_toml_string()).unwrap();
        assert_eq!(back, s);
    }
}

#[test]
fn a_bad_string_is_a_clear_scene_error() {
    let text = weir_text().replacen("h_over_dx = 20.0", "h_over_dx = \"fast\"", 1);
    let (f, r) = scene_error(&text);
    assert_eq!(f, "resolution.h_over_dx", "{r}");
    assert!(r.contains("\"fast\"") && r.contains("\"auto\""), "{r}");
}

#[test]
fn auto_needs_its_target_a_weir_and_no_dx() {
    let no_target = weir_text().replacen("h_over_dx = 20.0", "h_over_dx = \"auto\"", 1);
    let (f, r) = scene_error(&no_target);
    assert_eq!(f, "resolution.target_cd_error", "{r}");
    let stray = weir_text().replacen(
        "h_over_dx = 20.0",
        "h_over_dx = 20.0\ntarget_cd_error = 0.02",
        1,
    );
    let (f, r) = scene_error(&stray);
    assert_eq!(f, "resolution.target_cd_error", "{r}");
    assert!(r.contains("only applies"), "{r}");
    let with_dx = auto("0.03").replacen(
        "target_cd_error = 0.03",
        "target_cd_error = 0.03\ndx = 0.01",
        1,
    );
    assert_eq!(scene_error(&with_dx).0, "resolution.dx");
    let tank = include_str!("../examples/scenes/tank.toml").replacen(
        "h_over_dx = 40.0",
        "h_over_dx = \"auto\"\ntarget_cd_error = 0.02",
        1,
    );
    let (f, r) = scene_error(&tank);
    assert_eq!(f, "resolution.h_over_dx");
    assert!(r.contains("[weir]"), "{r}");
}
