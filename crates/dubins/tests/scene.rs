//! The view-circle scenes end to end: presets, costs against the paths they price, the figure.

use dubins::{Error, LegKind, Scene, ScenePreset};

#[test]
fn every_preset_prices_moves_by_the_paths_it_would_fly() {
    for preset in ScenePreset::ALL {
        for views in [1, 6, 12] {
            let scene = preset.scene(views).unwrap();
            let m = scene.distance_matrix().unwrap();
            for i in 0..views {
                assert_eq!(m.get(i, i).unwrap(), 0.0);
                for j in 0..views {
                    if i == j {
                        continue;
                    }
                    let t = scene.trajectory(&[i, j]).unwrap();
                    assert_eq!(t.legs().len(), 2);
                    assert!(matches!(t.legs()[0].kind, LegKind::Transit { from, to } if from == i && to == j));
                    assert!((t.length() - m.get(i, j).unwrap()).abs() <= 1e-9 * (1.0 + t.length()));
                    // The flight ends at the end of view j's acquisition segment.
                    assert!(t.end().distance(&scene.acquisition_end(j).unwrap()) < 1e-6);
                }
            }
            // Looping back to re-acquire a view costs more than the straight twice.
            assert!(scene.revisit_cost(0).unwrap() > 2.0 * scene.straight_length());
        }
    }
}

#[test]
fn the_budget_allows_a_few_moves_in_each_scene() {
    // Table 1's budgets against 12-view costs: every scene affords at least one move to any
    // view, and S1 (wide circle, small budget) cannot afford two long moves.
    for preset in ScenePreset::ALL {
        let scene = preset.scene(12).unwrap();
        let m = scene.distance_matrix().unwrap();
        let worst = m.as_slice().iter().copied().fold(0.0, f64::max);
        assert!(worst < scene.distance_budget(), "{preset:?}: {worst}");
    }
    let s1 = ScenePreset::S1.scene(12).unwrap();
    let m = s1.distance_matrix().unwrap();
    assert!(m.get(0, 6).unwrap() + m.get(6, 0).unwrap() > s1.distance_budget());
}

#[test]
fn bad_views_are_typed_errors() {
    let scene = ScenePreset::S2.scene(6).unwrap();
    assert!(matches!(scene.move_cost(0, 6), Err(Error::ViewOutOfRange { view: 6, views: 6 })));
    assert!(matches!(scene.view_pose(9), Err(Error::ViewOutOfRange { view: 9, .. })));
    assert!(matches!(Scene::preset(ScenePreset::S2, 0), Err(Error::NoViews { views: 0 })));
    let t = scene.trajectory(&[0, 3]).unwrap();
    assert!(matches!(t.pose_at(t.length() + 1.0), Err(Error::ArcLengthOutOfRange { .. })));
    assert!(matches!(t.sample(0.0), Err(Error::InvalidStep { .. })));
}

#[cfg(feature = "svg")]
#[test]
fn the_figure_shows_every_view_and_the_route() {
    use dubins::{SvgSpec, render_svg};
    for preset in ScenePreset::ALL {
        let scene = preset.scene(12).unwrap();
        let svg = render_svg(&scene, &[0, 3, 7], &SvgSpec::default()).unwrap();
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        for k in 0..12 {
            assert!(svg.contains(&format!("\n{k}\n</text>")), "{preset:?}: label {k}");
        }
        assert!(svg.contains("route 0 → 3 → 7"));
        assert!(svg.contains("Dubins transits"));
        // The scene alone draws no transit.
        let bare = render_svg(&scene, &[], &SvgSpec::default()).unwrap();
        assert!(!bare.contains("Dubins transits"));
    }
    let scene = ScenePreset::S1.scene(12).unwrap();
    assert!(matches!(render_svg(&scene, &[0, 12], &SvgSpec::default()), Err(Error::ViewOutOfRange { view: 12, .. })));
}

#[cfg(feature = "serde")]
#[test]
fn scenes_round_trip_through_json_and_are_validated() {
    let scene = ScenePreset::S3.scene(6).unwrap();
    let json = serde_json::to_string(&scene).unwrap();
    let back: Scene = serde_json::from_str(&json).unwrap();
    assert_eq!(back, scene);
    let bad = json.replace("\"turning_radius\":800.0", "\"turning_radius\":-1.0");
    assert_ne!(bad, json);
    assert!(serde_json::from_str::<Scene>(&bad).is_err());
    let pose: dubins::Pose = serde_json::from_str(r#"{"x":1.0,"y":2.0,"heading":0.5}"#).unwrap();
    assert_eq!(pose, dubins::Pose::new(1.0, 2.0, 0.5));
}
