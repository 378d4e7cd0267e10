//! In-place .osim edits change only the addressed values.
use predgait_personalize::osim_edit::OsimText;

const XML: &str = r#"<?xml version="1.0"?>
<OpenSimDocument Version="40000">
  <!-- a comment that must survive -->
  <Model name="m">
    <BodySet><objects>
      <Body name="pelvis"><mass>10.5</mass><inertia>1 2 3 0 0 0</inertia></Body>
    </objects></BodySet>
    <ForceSet><objects>
      <Thelen2003Muscle name="soleus_r">
        <optimal_fiber_length> 0.05 </optimal_fiber_length>
        <HuntCrossleyForce::ContactParametersSet/>
      </Thelen2003Muscle>
      <Marker name="pelvis"><location>0 0 0</location></Marker>
    </objects></ForceSet>
  </Model>
</OpenSimDocument>
"#;

#[test]
fn only_the_values_change() {
    let mut t = OsimText::new("m.osim".into(), XML.into());
    assert_eq!(t.get_numbers("soleus_r", &["optimal_fiber_length"]).unwrap(), vec![0.05]);
    t.set_number("soleus_r", &["optimal_fiber_length"], 0.1 * 0.35).unwrap();
    t.set_numbers("Body:pelvis", &["inertia"], &[2.0, 4.0, 6.0, 0.0, 0.0, 0.0]).unwrap();
    let out = t.render();
    let expect = XML
        .replace(
            "<optimal_fiber_length> 0.05 </optimal_fiber_length>",
            "<optimal_fiber_length> 0.034999999999999996 </optimal_fiber_length>",
        )
        .replace("<inertia>1 2 3 0 0 0</inertia>", "<inertia>2.0 4.0 6.0 0.0 0.0 0.0</inertia>");
    assert_eq!(out, expect);
    // Round trip: the written decimal reads back as the same double.
    assert_eq!(OsimText::new("x".into(), out).get_numbers("soleus_r", &["optimal_fiber_length"]).unwrap(), vec![0.1 * 0.35]);
    assert_eq!(t.n_edits(), 2);
}

#[test]
fn bad_addresses_are_errors() {
    let mut t = OsimText::new("m.osim".into(), XML.into());
    let e = t.set_number("nope", &["mass"], 1.0).unwrap_err().to_string();
    assert!(e.contains("m.osim") && e.contains("nope/mass") && e.contains("no component"), "{e}");
    let e = t.set_number("pelvis", &["mass"], 1.0).unwrap_err().to_string();
    assert!(e.contains("several components"), "{e}");
    let e = t.set_number("Body:pelvis", &["density"], 1.0).unwrap_err().to_string();
    assert!(e.contains("no <density>"), "{e}");
    let e = OsimText::new("b.osim".into(), "<a><b name='x'>1</a>".into()).set_number("x", &[], 2.0).unwrap_err().to_string();
    assert!(e.contains("b.osim") && e.contains("invalid XML"), "{e}");
}
