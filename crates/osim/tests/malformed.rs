//! Bad input gives a clear error naming the file, line and element — never a
//! panic, never a silent default.
use predgait_osim::parse_osim;

/// A small valid OpenSim 4.x model: ground → pelvis (PinJoint), one muscle.
fn model(replace: &[(&str, &str)]) -> String {
    let mut s = r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="tiny">
    <gravity>0 -9.80665 0</gravity>
    <Ground name="ground"/>
    <BodySet name="bodyset"><objects>
      <Body name="pelvis">
        <mass>10</mass>
        <mass_center>0 0 0</mass_center>
        <inertia>1 1 1 0 0 0</inertia>
      </Body>
      <Body name="femur">
        <mass>5</mass>
        <mass_center>0 -0.2 0</mass_center>
        <inertia>0.1 0.02 0.1 0 0 0</inertia>
      </Body>
    </objects></BodySet>
    <JointSet name="jointset"><objects>
      <PinJoint name="ground_pelvis">
        <socket_parent_frame>/ground</socket_parent_frame>
        <socket_child_frame>pelvis</socket_child_frame>
        <coordinates><Coordinate name="pelvis_tilt"><range>-1 1</range></Coordinate></coordinates>
      </PinJoint>
      <CustomJoint name="hip">
        <socket_parent_frame>pelvis_offset</socket_parent_frame>
        <socket_child_frame>/bodyset/femur</socket_child_frame>
        <coordinates><Coordinate name="hip_flexion"><default_value>0.1</default_value><range>-1 2</range></Coordinate></coordinates>
        <frames>
          <PhysicalOffsetFrame name="pelvis_offset">
            <socket_parent>/bodyset/pelvis</socket_parent>
            <translation>-0.05 -0.07 0.08</translation>
            <orientation>0 0 0</orientation>
          </PhysicalOffsetFrame>
        </frames>
        <SpatialTransform>
          <TransformAxis name="rotation1"><coordinates>hip_flexion</coordinates><axis>0 0 1</axis>
            <LinearFunction name="function"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>
          <TransformAxis name="translation1"><coordinates>hip_flexion</coordinates><axis>1 0 0</axis>
            <SimmSpline name="function"><x>-1 0 1 2</x><y>0 0.01 0.015 0.02</y></SimmSpline></TransformAxis>
        </SpatialTransform>
      </CustomJoint>
    </objects></JointSet>
    <ForceSet name="forceset"><objects>
      <Thelen2003Muscle name="iliacus">
        <GeometryPath name="geometrypath"><PathPointSet><objects>
          <PathPoint name="p1"><socket_parent_frame>/bodyset/pelvis</socket_parent_frame><location>0 0.1 0</location></PathPoint>
          <PathPoint name="p2"><socket_parent_frame>/bodyset/femur</socket_parent_frame><location>0.02 -0.05 0</location></PathPoint>
        </objects></PathPointSet></GeometryPath>
        <max_isometric_force>1000</max_isometric_force>
        <optimal_fiber_length>0.1</optimal_fiber_length>
        <tendon_slack_length>0.1</tendon_slack_length>
      </Thelen2003Muscle>
    </objects></ForceSet>
  </Model>
</OpenSimDocument>
"#
    .to_string();
    for (from, to) in replace {
        assert!(s.contains(from), "test template lacks {from}");
        s = s.replacen(from, to, 1);
    }
    s
}

/// Parse, expect an error, and check it names the file and mentions `words`.
fn expect_err(text: &str, words: &[&str]) -> String {
    let e = parse_osim(text, "tiny.osim").expect_err("expected an error");
    let msg = e.to_string();
    assert!(msg.starts_with("tiny.osim:"), "error does not name the file: {msg}");
    for w in words {
        assert!(msg.contains(w), "error '{msg}' does not mention '{w}'");
    }
    msg
}

#[test]
fn template_is_valid() {
    let m = parse_osim(&model(&[]), "tiny.osim").unwrap();
    assert_eq!(m.bodies.len(), 2);
    assert_eq!(m.joints.len(), 2);
    assert_eq!(m.joints[1].parent.body, "pelvis");
    assert_eq!(m.joints[1].parent.offsets.len(), 1);
}

#[test]
fn truncated_xml() {
    let t = model(&[]);
    let msg = expect_err(&t[..t.len() / 2], &["malformed XML"]);
    assert!(msg.contains(':'), "{msg}");
}

#[test]
fn wrong_root_and_missing_version() {
    expect_err("<Model/>", &["OpenSimDocument"]);
    expect_err("<OpenSimDocument><Model/></OpenSimDocument>", &["Version"]);
    expect_err("<OpenSimDocument Version=\"abc\"><Model/></OpenSimDocument>", &["Version", "abc"]);
}

#[test]
fn unknown_joint_class() {
    expect_err(
        &model(&[("<PinJoint name=\"ground_pelvis\">", "<EllipsoidJoint name=\"ground_pelvis\">"), ("</PinJoint>", "</EllipsoidJoint>")]),
        &["EllipsoidJoint", "ground_pelvis"],
    );
}

#[test]
fn missing_body_referenced_by_joint() {
    expect_err(
        &model(&[("<socket_child_frame>/bodyset/femur</socket_child_frame>", "<socket_child_frame>/bodyset/thigh</socket_child_frame>")]),
        &["thigh", "does not exist"],
    );
    expect_err(&model(&[("<socket_parent>/bodyset/pelvis</socket_parent>", "<socket_parent>/bodyset/hips</socket_parent>")]), &["hips"]);
}

#[test]
fn missing_socket() {
    expect_err(&model(&[("<socket_parent_frame>/ground</socket_parent_frame>", "")]), &["socket_parent_frame", "ground_pelvis"]);
}

#[test]
fn nan_and_bad_numbers() {
    expect_err(&model(&[("<mass>10</mass>", "<mass>NaN</mass>")]), &["mass", "non-finite", "tiny.osim:8:"]);
    expect_err(&model(&[("<mass>10</mass>", "<mass>ten</mass>")]), &["mass", "ten"]);
    expect_err(
        &model(&[("<max_isometric_force>1000</max_isometric_force>", "<max_isometric_force>nan</max_isometric_force>")]),
        &["iliacus", "max_isometric_force"],
    );
    expect_err(
        &model(&[("<max_isometric_force>1000</max_isometric_force>", "<max_isometric_force>-5</max_isometric_force>")]),
        &["iliacus", "positive"],
    );
    expect_err(&model(&[("<mass>10</mass>", "<mass>-1</mass>")]), &["negative mass"]);
    expect_err(&model(&[("<mass_center>0 0 0</mass_center>", "<mass_center>0 0</mass_center>")]), &["mass_center", "3 numbers"]);
    expect_err(&model(&[("<range>-1 2</range>", "<range>2 -1</range>")]), &["hip_flexion", "range"]);
    expect_err(&model(&[("<default_value>0.1</default_value>", "<default_value>inf</default_value>")]), &["default_value"]);
}

#[test]
fn duplicate_names() {
    expect_err(&model(&[("<Body name=\"femur\">", "<Body name=\"pelvis\">")]), &["duplicate body name 'pelvis'"]);
    expect_err(
        &model(&[("<Coordinate name=\"hip_flexion\">", "<Coordinate name=\"pelvis_tilt\">")]),
        &["duplicate coordinate name 'pelvis_tilt'"],
    );
    let two = model(&[(
        "</Thelen2003Muscle>",
        "</Thelen2003Muscle><CoordinateActuator name=\"iliacus\"><coordinate>hip_flexion</coordinate></CoordinateActuator>",
    )]);
    expect_err(&two, &["duplicate force name 'iliacus'"]);
}

#[test]
fn unknown_force_and_function_classes() {
    let t = model(&[("</Thelen2003Muscle>", "</Thelen2003Muscle><ExpressionBasedBushingForce name=\"bush\"/>")]);
    expect_err(&t, &["ExpressionBasedBushingForce", "bush", "unsupported force class"]);
    let t = model(&[(
        "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction>",
        "<Sine name=\"function\"><amplitude>1</amplitude></Sine>",
    )]);
    expect_err(&t, &["Sine", "unsupported function class"]);
}

#[test]
fn bad_splines() {
    expect_err(&model(&[("<x>-1 0 1 2</x>", "<x>-1 1 0 2</x>")]), &["strictly increasing"]);
    expect_err(&model(&[("<x>-1 0 1 2</x>", "<x>-1 0 1</x>")]), &["x has 3 values but y has 4"]);
    expect_err(&model(&[("<coefficients>1 0</coefficients>", "<coefficients>1</coefficients>")]), &["LinearFunction needs 2 coefficients"]);
}

#[test]
fn bad_paths() {
    let one_point = model(&[(
        "<PathPoint name=\"p2\"><socket_parent_frame>/bodyset/femur</socket_parent_frame><location>0.02 -0.05 0</location></PathPoint>",
        "",
    )]);
    expect_err(&one_point, &["fewer than 2 path points", "iliacus"]);
    let bad_body = model(&[(
        "<socket_parent_frame>/bodyset/femur</socket_parent_frame><location>0.02",
        "<socket_parent_frame>/bodyset/tibia</socket_parent_frame><location>0.02",
    )]);
    expect_err(&bad_body, &["tibia"]);
    let wrap = model(&[(
        "</PathPointSet>",
        "</PathPointSet><PathWrapSet><objects><PathWrap name=\"w\"><wrap_object>nowhere</wrap_object></PathWrap></objects></PathWrapSet>",
    )]);
    expect_err(&wrap, &["nowhere", "wrap object"]);
    let unknown_point = model(&[
        ("<PathPoint name=\"p1\">", "<ViaPoint name=\"p1\">"),
        ("<location>0 0.1 0</location></PathPoint>", "<location>0 0.1 0</location></ViaPoint>"),
    ]);
    expect_err(&unknown_point, &["ViaPoint"]);
}

#[test]
fn transform_axis_with_foreign_coordinate() {
    expect_err(
        &model(&[("<coordinates>hip_flexion</coordinates><axis>0 0 1</axis>", "<coordinates>pelvis_tilt</coordinates><axis>0 0 1</axis>")]),
        &["pelvis_tilt", "not a coordinate of joint 'hip'"],
    );
}

#[test]
fn unknown_model_element_and_constraint() {
    expect_err(&model(&[("<gravity>", "<Telescope/><gravity>")]), &["unknown model element <Telescope>"]);
    let c = model(&[("<ForceSet", "<ConstraintSet><objects><WeldConstraint name=\"weld\"/></objects></ConstraintSet><ForceSet")]);
    expect_err(&c, &["WeldConstraint", "unsupported constraint"]);
}

#[test]
fn missing_file() {
    let e = predgait_osim::read_osim(std::path::Path::new("/nonexistent/model.osim")).unwrap_err();
    assert!(e.to_string().contains("/nonexistent/model.osim"), "{e}");
    assert!(e.to_string().contains("cannot read"), "{e}");
}

#[test]
fn model_values_that_would_give_nan_later() {
    // Inertia with a negative principal moment (diagonal positive, products too large).
    let m = expect_err(
        &model(&[("<inertia>0.1 0.02 0.1 0 0 0</inertia>", "<inertia>0.1 0.02 0.1 0.5 0 0</inertia>")]),
        &["Body[femur]/inertia", "not positive semi-definite"],
    );
    assert!(m.starts_with("tiny.osim:15:"), "{m}");
    expect_err(&model(&[("<inertia>1 1 1 0 0 0</inertia>", "<inertia>-1 1 1 0 0 0</inertia>")]), &["Body[pelvis]/inertia"]);
    expect_err(&model(&[("<mass>5</mass>", "<mass>-5</mass>")]), &["Body[femur]/mass", "negative mass"]);
    // A massless, inertia-less leaf body moved by a joint: singular.
    expect_err(
        &model(&[("<mass>5</mass>", "<mass>0</mass>"), ("<inertia>0.1 0.02 0.1 0 0 0</inertia>", "<inertia>0 0 0 0 0 0</inertia>")]),
        &["Body[femur]/mass", "zero mass and inertia", "joint 'hip'", "hip_flexion"],
    );
    // Massless with inertia, or massless with a massive child, is fine.
    parse_osim(&model(&[("<mass>5</mass>", "<mass>0</mass>")]), "tiny.osim").unwrap();
    parse_osim(
        &model(&[("<mass>10</mass>", "<mass>0</mass>"), ("<inertia>1 1 1 0 0 0</inertia>", "<inertia>0 0 0 0 0 0</inertia>")]),
        "tiny.osim",
    )
    .unwrap();
    let mus = |tag: &str, v: &str| {
        model(&[(
            "<tendon_slack_length>0.1</tendon_slack_length>",
            &format!("<tendon_slack_length>0.1</tendon_slack_length><{tag}>{v}</{tag}>"),
        )])
    };
    expect_err(&mus("default_activation", "5"), &["Thelen2003Muscle[iliacus]/default_activation", "[0, 1]", "5"]);
    expect_err(&mus("FmaxTendonStrain", "0"), &["iliacus]/FmaxTendonStrain", "must be positive"]);
    expect_err(&mus("FmaxMuscleStrain", "-0.1"), &["iliacus]/FmaxMuscleStrain", "must be positive"]);
    expect_err(&mus("pennation_angle_at_optimal", "1.5708"), &["iliacus]/pennation_angle_at_optimal", "outside"]);
    expect_err(
        &model(&[("<max_isometric_force>1000</max_isometric_force>", "<max_isometric_force>-1000</max_isometric_force>")]),
        &["iliacus]/max_isometric_force", "must be positive"],
    );
}

#[test]
fn deep_nesting_is_refused_quickly() {
    // 10 000 nested MultiplierFunctions used to take memory quadratic in the depth.
    let n = 10_000;
    let xml = format!(
        "{}<Constant><value>1</value></Constant>{}",
        "<MultiplierFunction><scale>1</scale><function>".repeat(n),
        "</function></MultiplierFunction>".repeat(n)
    );
    let start = std::time::Instant::now();
    let e = predgait_osim::parse_function(&xml, "deep.xml").unwrap_err().to_string();
    assert!(e.starts_with("deep.xml:1:") && e.contains("nested more than 256"), "{e}");
    assert!(start.elapsed().as_secs_f64() < 2.0);
    // Moderate nesting still reads.
    let xml = format!(
        "{}<Constant><value>2</value></Constant>{}",
        "<MultiplierFunction><scale>1</scale><function>".repeat(50),
        "</function></MultiplierFunction>".repeat(50)
    );
    predgait_osim::parse_function(&xml, "ok.xml").unwrap();
}

#[test]
fn devices_are_not_models() {
    let e = predgait_osim::read_osim(std::path::Path::new("/dev/zero")).unwrap_err().to_string();
    assert!(e.starts_with("/dev/zero:") && e.contains("not a regular file"), "{e}");
}
