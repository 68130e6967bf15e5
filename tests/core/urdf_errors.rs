//! URDF problems produce errors that name the element.

use physv2a_core::robot::{ModelOptions, model_from_urdf_str};

fn err(urdf: &str, tip: Option<&str>) -> String {
    let opts = ModelOptions {
        tip: tip.map(str::to_owned),
        ..ModelOptions::default()
    };
    model_from_urdf_str(urdf, "test.urdf", &opts)
        .unwrap_err()
        .to_string()
}

const TWO: &str = r#"<robot name="r">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="fixed"><parent link="b"/><child link="c"/></joint>
</robot>"#;

#[test]
fn missing_tip_is_named() {
    let e = err(TWO, Some("nope"));
    assert!(
        e.contains("tip link \"nope\"") && e.contains("does not exist"),
        "{e}"
    );
}

#[test]
fn loop_is_named() {
    let urdf = TWO.replace(
        "</robot>",
        r#"<joint name="j3" type="fixed"><parent link="c"/><child link="b"/></joint></robot>"#,
    );
    let e = err(&urdf, Some("c"));
    assert!(e.contains("link \"b\"") && e.contains("loop"), "{e}");
}

#[test]
fn chain_without_movable_joint_is_named() {
    let urdf = TWO.replace("type=\"revolute\"", "type=\"fixed\"");
    let e = err(&urdf, Some("c"));
    assert!(e.contains("no movable joint"), "{e}");
}

#[test]
fn revolute_without_limits_is_named() {
    let urdf = TWO.replace(
        r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        "",
    );
    let e = err(&urdf, Some("c"));
    assert!(e.contains("joint \"j1\"") && e.contains("no <limit"), "{e}");
}

#[test]
fn continuous_without_limits_is_fine_and_wraps() {
    let urdf = TWO
        .replace("type=\"revolute\"", "type=\"continuous\"")
        .replace(
            r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
            "",
        );
    let m = model_from_urdf_str(&urdf, "t", &ModelOptions::default()).unwrap();
    assert_eq!(m.tip_link, "c");
    assert_eq!(m.joints[0].lower, -std::f64::consts::PI);
    let mut q = [4.0];
    m.project_to_limits(&mut q);
    assert!((q[0] - (4.0 - std::f64::consts::TAU)).abs() < 1e-12);
}

#[test]
fn ambiguous_default_tip_lists_the_leaves() {
    let urdf = TWO.replace(
        "</robot>",
        r#"<link name="d"/><joint name="j4" type="fixed"><parent link="b"/><child link="d"/></joint></robot>"#,
    );
    let e = err(&urdf, None);
    assert!(
        e.contains("c") && e.contains("d") && e.contains("--tip"),
        "{e}"
    );
}

#[test]
fn malformed_xml_is_reported() {
    let e = err("<robot name=\"x\"><link name=\"a\"></robot>", None);
    assert!(e.contains("test.urdf"), "{e}");
}

#[test]
fn inertials_are_read_and_bad_ones_are_named() {
    // The Panda's link1 as franka_description gives it.
    let m = physv2a_core::robot::Robot::load("panda", &Default::default()).unwrap();
    let l = m.links.iter().find(|l| l.name == "panda_link1").unwrap();
    assert_eq!(l.inertial.mass, 2.7907);
    assert_eq!(l.inertial.origin.pos.z, -0.04762);
    assert_eq!(l.inertial.inertia[0], 0.01564782655);
    assert_eq!(l.inertial.inertia[4], -0.00248480843);
    // A link without <inertial> has mass 0.
    let two = model_from_urdf_str(TWO, "test.urdf", &ModelOptions::default()).unwrap();
    assert!(two.links.iter().all(|l| l.inertial.mass == 0.0));
    let with = |inertial: &str| {
        TWO.replace(
            r#"<link name="b"/>"#,
            &format!(r#"<link name="b"><inertial>{inertial}</inertial></link>"#),
        )
    };
    let good = r#"<origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1.5"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>"#;
    let m = model_from_urdf_str(&with(good), "test.urdf", &ModelOptions::default()).unwrap();
    let b = m.links.iter().find(|l| l.name == "b").unwrap();
    assert_eq!((b.inertial.mass, b.inertial.origin.pos.z), (1.5, 0.1));
    let e = err(&with(&good.replace("1.5", "-1")), Some("c"));
    assert!(
        e.contains("link \"b\" <inertial>") && e.contains("mass -1"),
        "{e}"
    );
    let e = err(
        &with(&good.replace("ixx=\"0.1\"", "ixx=\"NaN\"")),
        Some("c"),
    );
    assert!(
        e.contains("link \"b\" <inertial>") && e.contains("not finite"),
        "{e}"
    );
}
