//! Unit tests of scenes: parsing, the geometry setters, rejected fields.

use super::*;
use crate::error::Error;

#[test]
fn builtin_tank_parses() {
    let s = Scene::builtin("tank").unwrap();
    assert_eq!(s.name, "tank");
    assert!((s.dx() - 0.5 / 40.0).abs() < 1e-15);
    assert!((s.t_end() - 100.0 * (0.5f64 / 9.81).sqrt()).abs() < 1e-12);
}

#[test]
fn weir_geometry_setters_move_the_plate_and_its_gauges() {
    let mut s = Scene::builtin("weir").unwrap();
    s.set_weir(0.25, 1.2).unwrap();
    let w = s.weir.clone().unwrap();
    assert_eq!((w.height, w.crest_x), (0.25, 1.2));
    assert!(s
        .wall
        .iter()
        .any(|b| b.bevel && b.x[0] == 1.2 && b.z[1] == 0.25));
    let q = rehbock_discharge(9.81, 0.25, w.design_head);
    assert!((q - 0.203).abs() < 1e-9);
    // The length runs from the inflow threshold (x = 0.2 m in `weir`).
    s.set_flume_length(2.4).unwrap();
    assert!((s.outflow.as_ref().unwrap().x - 2.6).abs() < 1e-12);
    assert!(s.set_flume_length(1.0).is_err());
    assert!(Scene::builtin("tank").unwrap().set_weir(0.3, 1.0).is_err());
}

#[test]
fn bad_scenes_are_rejected_with_the_field() {
    let good = Scene::builtin("tank").unwrap().to_toml_string();
    let unknown = good.replacen("[scheme]", "[scheme]\nbogus_switch = true", 1);
    match Scene::from_toml_str(&unknown) {
        Err(Error::Scene { field, .. }) => assert_eq!(field, "bogus_switch"),
        other => panic!("{other:?}"),
    }
    let neg = good.replacen("h_over_dx = 40.0", "h_over_dx = -3.0", 1);
    match Scene::from_toml_str(&neg) {
        Err(Error::Scene { field, .. }) => assert_eq!(field, "resolution.h_over_dx"),
        other => panic!("{other:?}"),
    }
    let wrong_type = good.replacen("cfl = 0.8", "cfl = \"fast\"", 1);
    match Scene::from_toml_str(&wrong_type) {
        Err(Error::Scene { field, reason }) => {
            assert!(field.contains("cfl"), "{field}: {reason}")
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(Scene::builtin("nope"), Err(Error::Input(_))));
}
