//! Reader of OpenSim `.osim` model files, versions 3.x (`Version="30000"`,
//! joints nested in bodies) and 4.x (JointSet with offset frames).

use crate::error::Result;
use crate::spec::*;
use crate::xml::{Ctx, El};
use std::collections::HashSet;
use std::path::Path;

/// Read and parse an `.osim` file.
pub fn read_osim(path: &Path) -> Result<OsimModel> {
    let text = crate::input::read_text_file(path, crate::input::MAX_OSIM_BYTES)?;
    parse_osim(&text, &path.display().to_string())
}

/// Parse a standalone function element, e.g. `<SimmSpline><x>…</x><y>…</y></SimmSpline>`.
pub fn parse_function(xml: &str, file: &str) -> Result<FunctionSpec> {
    let text = xml.replace("::", "__");
    let doc = crate::input::parse_xml(&text, file)?;
    let ctx = Ctx::new(file.to_string(), &doc);
    read_function(&ctx.root())
}

/// Function classes predgait evaluates.
const FUNCTION_CLASSES: &[&str] = &[
    "Constant",
    "LinearFunction",
    "SimmSpline",
    "NaturalCubicSpline",
    "GCVSpline",
    "PiecewiseLinearFunction",
    "PolynomialFunction",
    "MultiplierFunction",
];

/// Function classes OpenSim has but predgait does not evaluate (clear error).
const UNSUPPORTED_FUNCTION_CLASSES: &[&str] = &[
    "PiecewiseConstantFunction",
    "StepFunction",
    "Sine",
    "LinearFunctionSpline",
    "ExpressionBasedFunction",
    "MultivariatePolynomialFunction",
    "FunctionAdapter",
];

/// Elements that are pure visuals or bookkeeping (no effect on physics).
fn is_ignorable(tag: &str) -> bool {
    matches!(
        tag,
        "FrameGeometry"
            | "attached_geometry"
            | "VisibleObject"
            | "Appearance"
            | "geometry"
            | "Mesh"
            | "Sphere"
            | "Cylinder"
            | "Brick"
            | "Ellipsoid"
            | "Arrow"
            | "display"
            | "credits"
            | "publications"
            | "length_units"
            | "force_units"
            | "assembly_accuracy"
            | "defaults"
            | "ControllerSet"
            | "ProbeSet"
            | "validatedMarkerSet"
            | "groups"
    )
}

/// Parse the text of an `.osim` file. `file` names it in errors.
pub fn parse_osim(text: &str, file: &str) -> Result<OsimModel> {
    // OpenSim writes nested class names such as
    // `HuntCrossleyForce::ContactParametersSet` as element names, which are not
    // valid namespaced XML names; rename them (same length, so positions hold).
    let text = text.replace("::", "__");
    let doc = crate::input::parse_xml(&text, file)?;
    let ctx = Ctx::new(file.to_string(), &doc);
    let root = ctx.root();
    if root.tag() != "OpenSimDocument" {
        return Err(root.err(format!("expected <OpenSimDocument> as the root element, found <{}>", root.tag())));
    }
    let version: u32 = match root.node.attribute("Version") {
        Some(v) => v.trim().parse().map_err(|_| root.err(format!("invalid Version attribute '{v}'")))?,
        None => return Err(root.err("missing Version attribute")),
    };
    let model_el = root.req("Model")?;
    let mut reader = Reader::default();
    reader.read_model(&model_el, version)?;
    reader.finish(&model_el, version)
}

/// A joint before its frame references are resolved.
struct RawJoint<'a, 'i> {
    el: El<'a, 'i>,
    name: String,
    kind: JointKind,
    parent_path: String,
    child_path: String,
    /// Fully formed frames for 3.x files.
    parent_v3: Option<FrameRef>,
    child_v3: Option<FrameRef>,
    /// Offset frames owned by the joint: name → (parent path, offset).
    frames: Vec<(String, String, Offset, El<'a, 'i>)>,
    coordinates: Vec<CoordinateSpec>,
    reverse: bool,
}

/// Items whose frame reference is resolved after all bodies and frames are known.
enum Pending<'a, 'i> {
    Marker { el: El<'a, 'i>, name: String, path: String, location: [f64; 3] },
    Contact { el: El<'a, 'i>, name: String, path: String, location: [f64; 3], orientation: [f64; 3], shape: ContactShape },
}

#[derive(Default)]
struct Reader<'a, 'i> {
    name: String,
    gravity: Option<[f64; 3]>,
    bodies: Vec<BodySpec>,
    /// The element of each body (same order as `bodies`), for errors.
    body_els: Vec<El<'a, 'i>>,
    ground_wraps: Vec<WrapObjectSpec>,
    joints: Vec<RawJoint<'a, 'i>>,
    /// Global offset frames: name → (parent path, offset, element).
    frames: Vec<(String, String, Offset, El<'a, 'i>)>,
    pending: Vec<Pending<'a, 'i>>,
    forces: Vec<(ForceSpec, El<'a, 'i>)>,
    constraints: Vec<ConstraintSpec>,
    /// Path points need frame resolution: (force index, path selector) handled in finish.
    ground_name: String,
}

impl<'a, 'i> Reader<'a, 'i> {
    fn read_model(&mut self, m: &El<'a, 'i>, version: u32) -> Result<()> {
        self.name = m.name().to_string();
        self.ground_name = "ground".into();
        for c in m.children() {
            let tag = c.tag();
            match tag {
                "gravity" => self.gravity = Some(c.as_f64s()?.try_into().map_err(|_| c.err("expected 3 numbers"))?),
                "Ground" => {
                    self.ground_name = if c.name().is_empty() { "ground".into() } else { c.name().to_string() };
                    self.read_wrap_set(&c, true)?;
                    self.read_body_components(&c)?;
                }
                "BodySet" => {
                    for b in c.set_objects() {
                        self.read_body(&b, version)?;
                    }
                }
                "JointSet" => {
                    for j in c.set_objects() {
                        let raw = self.read_joint_v4(&j)?;
                        self.joints.push(raw);
                    }
                }
                "ForceSet" => self.each(&c.set_objects(), Self::read_force)?,
                "ConstraintSet" => self.each(&c.set_objects(), Self::read_constraint)?,
                "MarkerSet" => self.each(&c.set_objects(), Self::read_marker)?,
                "ContactGeometrySet" => self.each(&c.set_objects(), Self::read_contact)?,
                "components" => self.each(&c.children(), Self::read_component)?,
                "ComponentSet" => self.each(&c.set_objects(), Self::read_component)?,
                "WrapObjectSet" => self.read_wrap_set(&c, true)?,
                "ControllerSet" => self.check_controllers(&c)?,
                t if is_ignorable(t) => {}
                other => return Err(c.err(format!("unknown model element <{other}>"))),
            }
        }
        Ok(())
    }

    /// Apply a reader to each element of a set.
    fn each(&mut self, items: &[El<'a, 'i>], mut read: impl FnMut(&mut Self, &El<'a, 'i>) -> Result<()>) -> Result<()> {
        for k in items {
            read(self, k)?;
        }
        Ok(())
    }

    fn check_controllers(&mut self, _c: &El<'a, 'i>) -> Result<()> {
        // Controllers only compute actuator controls; in predgait the controls
        // are the unknowns of the optimal-control problem, so they are ignored.
        Ok(())
    }

    /// A component under a model's `<components>` list.
    fn read_component(&mut self, k: &El<'a, 'i>) -> Result<()> {
        match k.tag() {
            "PhysicalOffsetFrame" => {
                let f = read_offset_frame(k)?;
                self.frames.push(f);
                Ok(())
            }
            "ContactSphere" | "ContactHalfSpace" | "ContactMesh" => self.read_contact(k),
            "Marker" => self.read_marker(k),
            t if is_ignorable(t) => Ok(()),
            _ => self.read_force(k),
        }
    }

    fn read_body_components(&mut self, b: &El<'a, 'i>) -> Result<()> {
        if let Some(comps) = b.child("components") {
            for k in comps.children() {
                match k.tag() {
                    "PhysicalOffsetFrame" => {
                        let mut f = read_offset_frame(&k)?;
                        // Relative parent `..` means the owning body.
                        if f.1 == ".." || f.1.is_empty() {
                            f.1 = if b.tag() == "Ground" { self.ground_name.clone() } else { b.name().to_string() };
                        }
                        self.frames.push(f);
                    }
                    t if is_ignorable(t) => {}
                    other => return Err(k.err(format!("unsupported component <{other}> inside a body"))),
                }
            }
        }
        Ok(())
    }

    fn read_body(&mut self, b: &El<'a, 'i>, version: u32) -> Result<()> {
        let name = b.name().to_string();
        if name.is_empty() {
            return Err(b.err("body without a name"));
        }
        if version < 40000 && name == "ground" {
            self.read_wrap_set(b, true)?;
            return Ok(());
        }
        let mass = b.f64_or("mass", 1.0)?;
        if mass < 0.0 {
            return Err(b.child("mass").unwrap_or_else(|| b.clone()).err(format!("negative mass {mass}")));
        }
        let mass_center = b.vec3_or("mass_center", [0.0; 3])?;
        let inertia = if version >= 40000 {
            b.vec_opt::<6>("inertia")?.unwrap_or([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
        } else {
            let g = |t: &str| b.f64_or(t, 0.0);
            [g("inertia_xx")?, g("inertia_yy")?, g("inertia_zz")?, g("inertia_xy")?, g("inertia_xz")?, g("inertia_yz")?]
        };
        if let Err(m) = check_inertia(&inertia) {
            let at = if version >= 40000 { b.child("inertia") } else { b.child("inertia_xx") };
            return Err(at.unwrap_or_else(|| b.clone()).err(m));
        }
        let wraps = self.parse_wrap_set(b)?;
        self.bodies.push(BodySpec { name: name.clone(), mass, mass_center, inertia, wrap_objects: wraps });
        self.body_els.push(b.clone());
        self.read_body_components(b)?;
        if version < 40000 {
            if let Some(jw) = b.child("Joint") {
                let js = jw.children();
                match js.len() {
                    0 => {}
                    1 => {
                        let raw = self.read_joint_v3(&js[0], &name)?;
                        self.joints.push(raw);
                    }
                    _ => return Err(jw.err("more than one joint in a body")),
                }
            }
        }
        Ok(())
    }

    fn parse_wrap_set(&self, b: &El<'a, 'i>) -> Result<Vec<WrapObjectSpec>> {
        let mut out = Vec::new();
        if let Some(ws) = b.child("WrapObjectSet") {
            for w in ws.set_objects() {
                out.push(read_wrap_object(&w)?);
            }
        }
        Ok(out)
    }

    fn read_wrap_set(&mut self, b: &El<'a, 'i>, ground: bool) -> Result<()> {
        let w = self.parse_wrap_set(b)?;
        if ground {
            self.ground_wraps.extend(w);
        }
        Ok(())
    }

    fn read_joint_v3(&mut self, j: &El<'a, 'i>, child_body: &str) -> Result<RawJoint<'a, 'i>> {
        let kind = read_joint_kind(j)?;
        let parent_body = j.req("parent_body")?.text().to_string();
        let parent = FrameRef {
            body: parent_body,
            offsets: vec![Offset {
                translation: j.vec3_or("location_in_parent", [0.0; 3])?,
                orientation: j.vec3_or("orientation_in_parent", [0.0; 3])?,
            }],
        };
        let child = FrameRef {
            body: child_body.to_string(),
            offsets: vec![Offset { translation: j.vec3_or("location", [0.0; 3])?, orientation: j.vec3_or("orientation", [0.0; 3])? }],
        };
        let mut coordinates = Vec::new();
        if let Some(cs) = j.child("CoordinateSet") {
            for c in cs.set_objects() {
                coordinates.push(read_coordinate(&c)?);
            }
        }
        let reverse = j.bool_or("reverse", false)?;
        Ok(RawJoint {
            el: j.clone(),
            name: j.name().to_string(),
            kind,
            parent_path: String::new(),
            child_path: String::new(),
            parent_v3: Some(parent),
            child_v3: Some(child),
            frames: Vec::new(),
            coordinates,
            reverse,
        })
    }

    fn read_joint_v4(&mut self, j: &El<'a, 'i>) -> Result<RawJoint<'a, 'i>> {
        let kind = read_joint_kind(j)?;
        let parent_path = j.req("socket_parent_frame")?.text().to_string();
        let child_path = j.req("socket_child_frame")?.text().to_string();
        let mut frames = Vec::new();
        if let Some(fs) = j.child("frames") {
            for f in fs.children() {
                if f.tag() != "PhysicalOffsetFrame" {
                    return Err(f.err(format!("unsupported frame class <{}>", f.tag())));
                }
                frames.push(read_offset_frame(&f)?);
            }
        }
        let mut coordinates = Vec::new();
        if let Some(cs) = j.child("coordinates") {
            for c in cs.children() {
                if c.tag() != "Coordinate" {
                    return Err(c.err(format!("unexpected <{}> in coordinates", c.tag())));
                }
                coordinates.push(read_coordinate(&c)?);
            }
        }
        Ok(RawJoint {
            el: j.clone(),
            name: j.name().to_string(),
            kind,
            parent_path,
            child_path,
            parent_v3: None,
            child_v3: None,
            frames,
            coordinates,
            reverse: false,
        })
    }

    fn read_marker(&mut self, k: &El<'a, 'i>) -> Result<()> {
        if k.tag() != "Marker" {
            return Err(k.err(format!("unsupported marker class <{}>", k.tag())));
        }
        let path = match k.child_text("socket_parent_frame") {
            Some(p) => p.to_string(),
            None => k.req("body")?.text().to_string(),
        };
        let location = k.vec3_or("location", [0.0; 3])?;
        self.pending.push(Pending::Marker { el: k.clone(), name: k.name().to_string(), path, location });
        Ok(())
    }

    fn read_contact(&mut self, k: &El<'a, 'i>) -> Result<()> {
        let shape = match k.tag() {
            "ContactSphere" => ContactShape::Sphere { radius: positive(k, "radius")? },
            "ContactHalfSpace" => ContactShape::HalfSpace,
            other => return Err(k.err(format!("unsupported contact geometry class <{other}>"))),
        };
        let path = match k.child_text("socket_frame") {
            Some(p) => p.to_string(),
            None => k.req("body_name")?.text().to_string(),
        };
        self.pending.push(Pending::Contact {
            el: k.clone(),
            name: k.name().to_string(),
            path,
            location: k.vec3_or("location", [0.0; 3])?,
            orientation: k.vec3_or("orientation", [0.0; 3])?,
            shape,
        });
        Ok(())
    }

    fn read_constraint(&mut self, k: &El<'a, 'i>) -> Result<()> {
        match k.tag() {
            "CoordinateCouplerConstraint" => {
                let enforced =
                    if k.child("isDisabled").is_some() { !k.bool_or("isDisabled", false)? } else { k.bool_or("isEnforced", true)? };
                let independent: Vec<String> = k.req("independent_coordinate_names")?.text().split_whitespace().map(String::from).collect();
                let dependent = k.req("dependent_coordinate_name")?.text().to_string();
                let fc = k.req("coupled_coordinates_function")?;
                let function = read_function_in(&fc)?;
                let scale_factor = k.f64_or("scale_factor", 1.0)?;
                self.constraints.push(ConstraintSpec::CoordinateCoupler {
                    name: k.name().to_string(),
                    enforced,
                    independent,
                    dependent,
                    function,
                    scale_factor,
                });
                Ok(())
            }
            other => Err(k.err(format!("unsupported constraint class <{other}> (predgait models CoordinateCouplerConstraint only)"))),
        }
    }

    fn read_force(&mut self, f: &El<'a, 'i>) -> Result<()> {
        let name = f.name().to_string();
        let applies_force = applies_force(f)?;
        let spec = match f.tag() {
            "Thelen2003Muscle" | "Millard2012EquilibriumMuscle" | "DeGrooteFregly2016Muscle" => {
                ForceSpec::Muscle(read_muscle(f, applies_force)?)
            }
            "CoordinateLimitForce" => ForceSpec::CoordinateLimitForce {
                name,
                applies_force,
                coordinate: f.req("coordinate")?.text().to_string(),
                upper_stiffness: f.f64_or("upper_stiffness", 1.0)?,
                upper_limit: f.f64_or("upper_limit", 0.0)?,
                lower_stiffness: f.f64_or("lower_stiffness", 1.0)?,
                lower_limit: f.f64_or("lower_limit", 0.0)?,
                damping: f.f64_or("damping", 0.001)?,
                transition: f.f64_or("transition", 0.1)?,
            },
            "HuntCrossleyForce" => {
                let mut params = Vec::new();
                let set = f
                    .child("HuntCrossleyForce__ContactParametersSet")
                    .or_else(|| f.child("contact_parameters"))
                    .ok_or_else(|| f.err("missing contact parameters"))?;
                for p in set.set_objects() {
                    params.push(HuntCrossleyParams {
                        geometry: p.req("geometry")?.text().split_whitespace().map(String::from).collect(),
                        stiffness: p.f64_or("stiffness", 0.0)?,
                        dissipation: p.f64_or("dissipation", 0.0)?,
                        static_friction: p.f64_or("static_friction", 0.0)?,
                        dynamic_friction: p.f64_or("dynamic_friction", 0.0)?,
                        viscous_friction: p.f64_or("viscous_friction", 0.0)?,
                    });
                }
                ForceSpec::HuntCrossleyForce { name, applies_force, params, transition_velocity: f.f64_or("transition_velocity", 0.01)? }
            }
            "SmoothSphereHalfSpaceForce" => ForceSpec::SmoothSphereHalfSpaceForce {
                name,
                applies_force,
                sphere: last_segment(f.req("socket_sphere")?.text()).to_string(),
                half_space: last_segment(f.req("socket_half_space")?.text()).to_string(),
                stiffness: f.f64_or("stiffness", 1.0)?,
                dissipation: f.f64_or("dissipation", 0.0)?,
                static_friction: f.f64_or("static_friction", 0.0)?,
                dynamic_friction: f.f64_or("dynamic_friction", 0.0)?,
                viscous_friction: f.f64_or("viscous_friction", 0.0)?,
                transition_velocity: f.f64_or("transition_velocity", 0.01)?,
                constant_contact_force: f.f64_or("constant_contact_force", 1e-5)?,
                hertz_smoothing: f.f64_or("hertz_smoothing", 300.0)?,
                hunt_crossley_smoothing: f.f64_or("hunt_crossley_smoothing", 50.0)?,
            },
            "CoordinateActuator" => ForceSpec::CoordinateActuator {
                name,
                applies_force,
                coordinate: f.req("coordinate")?.text().to_string(),
                optimal_force: f.f64_or("optimal_force", 1.0)?,
                min_control: f.f64_or_inf("min_control", f64::NEG_INFINITY)?,
                max_control: f.f64_or_inf("max_control", f64::INFINITY)?,
            },
            "ActivationCoordinateActuator" => ForceSpec::ActivationCoordinateActuator {
                name,
                applies_force,
                coordinate: f.req("coordinate")?.text().to_string(),
                optimal_force: f.f64_or("optimal_force", 1.0)?,
                min_control: f.f64_or_inf("min_control", f64::NEG_INFINITY)?,
                max_control: f.f64_or_inf("max_control", f64::INFINITY)?,
                activation_time_constant: f.f64_or("activation_time_constant", 0.01)?,
                default_activation: f.f64_or("default_activation", 0.5)?,
            },
            "PointActuator" => ForceSpec::PointActuator {
                name,
                applies_force,
                body: f.child_text("body").unwrap_or("").to_string(),
                point: f.vec3_or("point", [0.0; 3])?,
                point_is_global: f.bool_or("point_is_global", false)?,
                direction: f.vec3_or("direction", [1.0, 0.0, 0.0])?,
                force_is_global: f.bool_or("force_is_global", false)?,
                optimal_force: f.f64_or("optimal_force", 1.0)?,
            },
            "TorqueActuator" => ForceSpec::TorqueActuator {
                name,
                applies_force,
                body_a: f.child_text("bodyA").unwrap_or("").to_string(),
                body_b: f.child_text("bodyB").unwrap_or("").to_string(),
                axis: f.vec3_or("axis", [0.0, 0.0, 1.0])?,
                torque_is_global: f.bool_or("torque_is_global", true)?,
                optimal_force: f.f64_or("optimal_force", 1.0)?,
            },
            "SpringGeneralizedForce" => ForceSpec::SpringGeneralizedForce {
                name,
                applies_force,
                coordinate: f.req("coordinate")?.text().to_string(),
                stiffness: f.f64_or("stiffness", 0.0)?,
                rest_length: f.f64_or("rest_length", 0.0)?,
                viscosity: f.f64_or("viscosity", 0.0)?,
            },
            "Ligament" => ForceSpec::Ligament {
                name,
                applies_force,
                resting_length: f.f64_req("resting_length")?,
                pcsa_force: f.f64_req("pcsa_force")?,
                force_length_curve: read_function_in(&f.req("force_length_curve")?)?,
                path: read_geometry_path(&f.req("GeometryPath")?)?,
            },
            other => {
                return Err(f.err(format!(
                    "unsupported force class <{other}> '{name}': predgait does not model it, and ignoring it would change the dynamics"
                )))
            }
        };
        self.forces.push((spec, f.clone()));
        Ok(())
    }

    /// Resolve frame references and assemble the model.
    fn finish(self, m: &El<'a, 'i>, version: u32) -> Result<OsimModel> {
        let mut names = HashSet::new();
        for b in &self.bodies {
            if b.name == self.ground_name || !names.insert(b.name.clone()) {
                return Err(m.err(format!("duplicate body name '{}'", b.name)));
            }
        }
        let resolver = Resolver { bodies: &names, ground: &self.ground_name, global: &self.frames };

        let mut joints = Vec::new();
        let mut joint_names = HashSet::new();
        let mut coord_names = HashSet::new();
        for j in &self.joints {
            if !joint_names.insert(j.name.clone()) {
                return Err(j.el.err(format!("duplicate joint name '{}'", j.name)));
            }
            for c in &j.coordinates {
                if !coord_names.insert(c.name.clone()) {
                    return Err(j.el.err(format!("duplicate coordinate name '{}'", c.name)));
                }
            }
            let (parent, child) = if version < 40000 {
                let p = j.parent_v3.clone().expect("3.x joint has a parent frame");
                if p.body != self.ground_name && p.body != "ground" && !names.contains(&p.body) {
                    return Err(j.el.err(format!("joint '{}' names parent body '{}', which does not exist", j.name, p.body)));
                }
                let mut p = p;
                if p.body == "ground" {
                    p.body = self.ground_name.clone();
                }
                (p, j.child_v3.clone().expect("3.x joint has a child frame"))
            } else {
                (resolver.resolve(&j.parent_path, &j.frames, &j.el, 0)?, resolver.resolve(&j.child_path, &j.frames, &j.el, 0)?)
            };
            if j.reverse {
                return Err(j.el.err("reversed joints (<reverse>true</reverse>) are not supported"));
            }
            // Each transform axis must name coordinates of this joint.
            if let JointKind::Custom { axes } = &j.kind {
                for a in axes.iter() {
                    for c in &a.coordinates {
                        if !j.coordinates.iter().any(|k| &k.name == c) {
                            return Err(j.el.err(format!(
                                "transform axis '{}' names coordinate '{}', which is not a coordinate of joint '{}'",
                                a.name, c, j.name
                            )));
                        }
                    }
                }
            }
            let expected = expected_coordinate_count(&j.kind);
            if let Some(n) = expected {
                if j.coordinates.len() != n {
                    return Err(j.el.err(format!(
                        "{} '{}' needs {} coordinate(s), found {}",
                        j.kind.class_name(),
                        j.name,
                        n,
                        j.coordinates.len()
                    )));
                }
            }
            joints.push(JointSpec {
                name: j.name.clone(),
                kind: j.kind.clone(),
                parent,
                child,
                coordinates: j.coordinates.clone(),
                reverse: j.reverse,
            });
        }

        self.check_massless_subtrees(&joints)?;

        let mut markers = Vec::new();
        let mut contact_geometry = Vec::new();
        for p in &self.pending {
            match p {
                Pending::Marker { el, name, path, location } => {
                    markers.push(MarkerSpec { name: name.clone(), frame: resolver.resolve(path, &[], el, 0)?, location: *location })
                }
                Pending::Contact { el, name, path, location, orientation, shape } => contact_geometry.push(ContactGeometrySpec {
                    name: name.clone(),
                    frame: resolver.resolve(path, &[], el, 0)?,
                    location: *location,
                    orientation: *orientation,
                    shape: shape.clone(),
                }),
            }
        }

        // Path points reference frames by path: resolve them now.
        let mut forces = Vec::new();
        let mut force_names = HashSet::new();
        let wrap_names: HashSet<String> = self
            .bodies
            .iter()
            .flat_map(|b| b.wrap_objects.iter().map(|w| w.name.clone()))
            .chain(self.ground_wraps.iter().map(|w| w.name.clone()))
            .collect();
        for (mut f, el) in self.forces {
            if !force_names.insert(f.name().to_string()) {
                return Err(el.err(format!("duplicate force name '{}'", f.name())));
            }
            let path = match &mut f {
                ForceSpec::Muscle(m) => Some(&mut m.path),
                ForceSpec::Ligament { path, .. } => Some(path),
                _ => None,
            };
            if let Some(path) = path {
                for pt in &mut path.points {
                    let raw = std::mem::take(&mut pt.frame.body);
                    pt.frame = resolver.resolve(&raw, &[], &el, 0)?;
                }
                for w in &path.wraps {
                    if !wrap_names.contains(&w.wrap_object) {
                        return Err(el.err(format!("path wrap names wrap object '{}', which does not exist", w.wrap_object)));
                    }
                }
                if path.points.len() < 2 {
                    return Err(el.err(format!("path of '{}' has fewer than 2 path points", f.name())));
                }
            }
            forces.push(f);
        }

        let mut offset_frames = Vec::new();
        for (name, _, _, el) in &self.frames {
            offset_frames.push(OffsetFrameSpec { name: name.clone(), frame: resolver.resolve(name, &[], el, 0)? });
        }

        Ok(OsimModel {
            version,
            name: self.name,
            gravity: self.gravity.unwrap_or([0.0, -9.80665, 0.0]),
            bodies: self.bodies,
            ground_wrap_objects: self.ground_wraps,
            joints,
            offset_frames,
            markers,
            forces,
            contact_geometry,
            constraints: self.constraints,
        })
    }
}

impl<'a, 'i> Reader<'a, 'i> {
    /// Refuse a moving joint whose child subtree (the child body and every
    /// body below it) has neither mass nor inertia: its coordinates then
    /// have no inertia, the mass matrix is singular and the dynamics
    /// residual does not depend on their accelerations (Simbody likewise
    /// refuses a massless terminal body on a non-weld mobilizer; its
    /// articulated-body inertia would be singular). A massless body is fine
    /// when welded, with locked coordinates, or carrying massive children.
    fn check_massless_subtrees(&self, joints: &[JointSpec]) -> Result<()> {
        let index = |name: &str| self.bodies.iter().position(|b| b.name == name);
        // children[k]: bodies whose joint's parent frame is on body k.
        let mut children = vec![Vec::new(); self.bodies.len()];
        for j in joints {
            if let (Some(p), Some(c)) = (index(&j.parent.body), index(&j.child.body)) {
                children[p].push(c);
            }
        }
        let has_inertia = |k: usize| {
            let b = &self.bodies[k];
            b.mass > 0.0 || b.inertia.iter().any(|&v| v != 0.0)
        };
        for j in joints {
            if j.coordinates.iter().all(|c| c.locked) {
                continue;
            }
            let Some(root) = index(&j.child.body) else { continue };
            // Iterative walk with a visited set: a malformed file may loop.
            let mut seen = vec![false; self.bodies.len()];
            let mut stack = vec![root];
            let mut inertial = false;
            while let Some(k) = stack.pop() {
                if std::mem::replace(&mut seen[k], true) {
                    continue;
                }
                if has_inertia(k) {
                    inertial = true;
                    break;
                }
                stack.extend(children[k].iter().copied());
            }
            if !inertial {
                let b = &self.body_els[root];
                return Err(b.child("mass").unwrap_or_else(|| b.clone()).err(format!(
                    "body '{}' and the bodies below it have zero mass and inertia, but joint '{}' moves it \
                     (coordinates {}): the equations of motion would be singular; give it a mass or weld it",
                    self.bodies[root].name,
                    j.name,
                    j.coordinates.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
                )));
            }
        }
        Ok(())
    }
}

/// Check a body's inertia about its mass center (Ixx Iyy Izz Ixy Ixz Iyz):
/// a physical inertia matrix is symmetric (by construction from the six
/// values) positive semi-definite, i.e. its principal moments are ≥ 0
/// (relative tolerance 1e-9 × the largest entry, for rounding in files); a
/// negative moment makes the mass matrix indefinite. The triangle inequality
/// of the principal moments (I₁ + I₂ ≥ I₃), which a rigid body also obeys, is
/// not enforced: models OpenSim loads violate it slightly (the toes of
/// Falisse et al. 2022's PredSim model), and it does not make the problem
/// singular.
fn check_inertia(i: &[f64; 6]) -> std::result::Result<(), String> {
    let [xx, yy, zz, xy, xz, yz] = *i;
    let m = principal_moments(xx, yy, zz, xy, xz, yz);
    let scale = i.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m[0] < -1e-9 * scale {
        return Err(format!(
            "inertia is not positive semi-definite: principal moments {:.6e}, {:.6e}, {:.6e} (a moment is negative)",
            m[0], m[1], m[2]
        ));
    }
    Ok(())
}

/// Eigenvalues of a symmetric 3×3 matrix, ascending (closed form: Smith
/// 1961, "Eigenvalues of a symmetric 3 × 3 matrix", Commun. ACM 4(4)).
fn principal_moments(xx: f64, yy: f64, zz: f64, xy: f64, xz: f64, yz: f64) -> [f64; 3] {
    let p1 = xy * xy + xz * xz + yz * yz;
    let mut e = if p1 == 0.0 {
        [xx, yy, zz]
    } else {
        let q = (xx + yy + zz) / 3.0;
        let p2 = (xx - q).powi(2) + (yy - q).powi(2) + (zz - q).powi(2) + 2.0 * p1;
        let p = (p2 / 6.0).sqrt();
        let (a, b, c) = ((xx - q) / p, (yy - q) / p, (zz - q) / p);
        let (d, e, f) = (xy / p, xz / p, yz / p);
        let det = a * (b * c - f * f) - d * (d * c - f * e) + e * (d * f - b * e);
        let phi = (det / 2.0).clamp(-1.0, 1.0).acos() / 3.0;
        let e1 = q + 2.0 * p * phi.cos();
        let e3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
        [e1, 3.0 * q - e1 - e3, e3]
    };
    e.sort_by(f64::total_cmp);
    e
}

fn expected_coordinate_count(k: &JointKind) -> Option<usize> {
    match k {
        JointKind::Custom { .. } => None,
        JointKind::Pin | JointKind::Slider => Some(1),
        JointKind::Weld => Some(0),
        JointKind::Planar | JointKind::Ball => Some(3),
        JointKind::Universal => Some(2),
        JointKind::Free => Some(6),
    }
}

/// Resolves OpenSim component paths to a body plus offsets.
struct Resolver<'r, 'a, 'i> {
    bodies: &'r HashSet<String>,
    ground: &'r str,
    global: &'r [(String, String, Offset, El<'a, 'i>)],
}

impl<'r, 'a, 'i> Resolver<'r, 'a, 'i> {
    fn resolve(&self, path: &str, local: &[(String, String, Offset, El<'a, 'i>)], el: &El, depth: usize) -> Result<FrameRef> {
        if depth > 32 {
            return Err(el.err(format!("frame reference '{path}' is circular")));
        }
        let name = last_segment(path);
        if name.is_empty() {
            return Err(el.err("empty frame reference"));
        }
        if let Some((_, parent, off, fel)) = local.iter().find(|f| f.0 == name) {
            let mut fr = self.resolve(parent, local, fel, depth + 1)?;
            fr.offsets.push(*off);
            return Ok(fr);
        }
        if name == self.ground || name == "ground" {
            return Ok(FrameRef { body: self.ground.to_string(), offsets: vec![] });
        }
        if self.bodies.contains(name) {
            return Ok(FrameRef { body: name.to_string(), offsets: vec![] });
        }
        if let Some((_, parent, off, fel)) = self.global.iter().find(|f| f.0 == name) {
            let mut fr = self.resolve(parent, &[], fel, depth + 1)?;
            fr.offsets.push(*off);
            return Ok(fr);
        }
        Err(el.err(format!("frame '{path}' does not exist (no body or offset frame named '{name}')")))
    }
}

/// Last element of an OpenSim component path (`/bodyset/pelvis` → `pelvis`).
pub fn last_segment(path: &str) -> &str {
    path.trim().trim_end_matches('/').rsplit('/').next().unwrap_or("")
}

fn applies_force(f: &El) -> Result<bool> {
    if f.child("isDisabled").is_some() {
        Ok(!f.bool_or("isDisabled", false)?)
    } else {
        f.bool_or("appliesForce", true)
    }
}

fn positive(k: &El, tag: &str) -> Result<f64> {
    let c = k.req(tag)?;
    let v = c.as_f64()?;
    if v <= 0.0 {
        return Err(c.err(format!("must be positive, found {v}")));
    }
    Ok(v)
}

fn read_offset_frame<'a, 'i>(f: &El<'a, 'i>) -> Result<(String, String, Offset, El<'a, 'i>)> {
    let name = f.name().to_string();
    if name.is_empty() {
        return Err(f.err("offset frame without a name"));
    }
    let parent = f.child_text("socket_parent").unwrap_or("").to_string();
    let off = Offset { translation: f.vec3_or("translation", [0.0; 3])?, orientation: f.vec3_or("orientation", [0.0; 3])? };
    Ok((name, parent, off, f.clone()))
}

fn read_coordinate(c: &El) -> Result<CoordinateSpec> {
    let name = c.name().to_string();
    if name.is_empty() {
        return Err(c.err("coordinate without a name"));
    }
    let motion_type = match c.child_text("motion_type") {
        None => None,
        Some("rotational") => Some(MotionType::Rotational),
        Some("translational") => Some(MotionType::Translational),
        Some("coupled") => Some(MotionType::Coupled),
        Some(other) => return Err(c.err(format!("unknown motion_type '{other}'"))),
    };
    let range = c.vec_opt::<2>("range")?.unwrap_or([-std::f64::consts::PI, std::f64::consts::PI]);
    if range[0] > range[1] {
        return Err(c.err(format!("range minimum {} exceeds maximum {}", range[0], range[1])));
    }
    Ok(CoordinateSpec {
        name,
        motion_type,
        default_value: c.f64_or("default_value", 0.0)?,
        default_speed: c.f64_or("default_speed_value", 0.0)?,
        range,
        clamped: c.bool_or("clamped", false)?,
        locked: c.bool_or("locked", false)?,
        prescribed: c.bool_or("prescribed", false)?,
    })
}

fn read_joint_kind(j: &El) -> Result<JointKind> {
    Ok(match j.tag() {
        "CustomJoint" => {
            let st = j.req("SpatialTransform")?;
            let order = ["rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3"];
            let mut axes: Vec<TransformAxisSpec> = Vec::with_capacity(6);
            let tas: Vec<El> = st.children().into_iter().filter(|c| c.tag() == "TransformAxis").collect();
            for (i, want) in order.iter().enumerate() {
                let ta = tas.iter().find(|t| t.name() == *want).or_else(|| tas.get(i).filter(|t| t.name().is_empty()));
                match ta {
                    Some(ta) => axes.push(read_transform_axis(ta, want)?),
                    // An absent axis is a zero constant (OpenSim's default).
                    None => axes.push(TransformAxisSpec {
                        name: want.to_string(),
                        coordinates: vec![],
                        axis: default_axis(i),
                        function: FunctionSpec::Constant(0.0),
                    }),
                }
            }
            JointKind::Custom { axes: Box::new(axes.try_into().expect("six axes")) }
        }
        "PinJoint" => JointKind::Pin,
        "SliderJoint" => JointKind::Slider,
        "WeldJoint" => JointKind::Weld,
        "PlanarJoint" => JointKind::Planar,
        "UniversalJoint" => JointKind::Universal,
        "BallJoint" => JointKind::Ball,
        "FreeJoint" => JointKind::Free,
        other => return Err(j.err(format!("unsupported joint class <{other}> '{}'", j.name()))),
    })
}

fn default_axis(i: usize) -> [f64; 3] {
    match i % 3 {
        0 => [1.0, 0.0, 0.0],
        1 => [0.0, 1.0, 0.0],
        _ => [0.0, 0.0, 1.0],
    }
}

fn read_transform_axis(ta: &El, name: &str) -> Result<TransformAxisSpec> {
    let coordinates: Vec<String> = ta.child_text("coordinates").unwrap_or("").split_whitespace().map(String::from).collect();
    let axis = ta.vec3_or("axis", [1.0, 0.0, 0.0])?;
    let n = (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
    if n < 1e-12 {
        return Err(ta.err("transform axis has zero length"));
    }
    let function = match find_function(ta)? {
        Some(f) => f,
        None if coordinates.is_empty() => FunctionSpec::Constant(0.0),
        None => return Err(ta.err("transform axis with coordinates but no function")),
    };
    if coordinates.len() > 1 {
        return Err(ta.err("transform axis functions of more than one coordinate are not supported"));
    }
    if coordinates.is_empty() && !matches!(function, FunctionSpec::Constant(_)) {
        // A non-constant function of no coordinate is evaluated at 0 by OpenSim; keep it
        // as the constant it is.
    }
    Ok(TransformAxisSpec { name: name.to_string(), coordinates, axis: [axis[0] / n, axis[1] / n, axis[2] / n], function })
}

/// Find a function among the children of `el` (4.x: `<SimmSpline name="function">`;
/// 3.x: `<function><SimmSpline>`).
fn find_function(el: &El) -> Result<Option<FunctionSpec>> {
    for c in el.children() {
        let tag = c.tag();
        if tag == "function" {
            return Ok(Some(read_function_in(&c)?));
        }
        if FUNCTION_CLASSES.contains(&tag) {
            return Ok(Some(read_function(&c)?));
        }
        if UNSUPPORTED_FUNCTION_CLASSES.contains(&tag) || c.name() == "function" {
            return Err(c.err(format!("unsupported function class <{tag}>")));
        }
    }
    Ok(None)
}

/// The single function element inside a property element such as `<x_location>`.
fn read_function_in(el: &El) -> Result<FunctionSpec> {
    let kids = el.children();
    match kids.as_slice() {
        [one] => read_function(one),
        [] => Err(el.err("missing function")),
        _ => Err(el.err("expected exactly one function element")),
    }
}

fn read_xy(f: &El, min_points: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let xe = f.req("x")?;
    let x = xe.as_f64s()?;
    let y = f.req("y")?.as_f64s()?;
    if x.len() != y.len() {
        return Err(f.err(format!("x has {} values but y has {}", x.len(), y.len())));
    }
    if x.len() < min_points {
        return Err(f.err(format!("needs at least {min_points} points, found {}", x.len())));
    }
    if x.windows(2).any(|w| w[1] <= w[0]) {
        return Err(xe.err("x values must be strictly increasing"));
    }
    Ok((x, y))
}

fn read_function(f: &El) -> Result<FunctionSpec> {
    Ok(match f.tag() {
        "Constant" => FunctionSpec::Constant(f.f64_or("value", 0.0)?),
        "LinearFunction" => {
            let ce = f.req("coefficients")?;
            let c = ce.as_f64s()?;
            if c.len() != 2 {
                return Err(ce.err(format!("LinearFunction needs 2 coefficients (slope intercept), found {}", c.len())));
            }
            FunctionSpec::Linear { slope: c[0], intercept: c[1] }
        }
        "SimmSpline" => {
            let (x, y) = read_xy(f, 2)?;
            FunctionSpec::SimmSpline { x, y }
        }
        "NaturalCubicSpline" => {
            // OpenSim 4.x renames NaturalCubicSpline to SimmSpline on load
            // (Object::renameType), so it is evaluated as a SimmSpline.
            let (x, y) = read_xy(f, 2)?;
            FunctionSpec::SimmSpline { x, y }
        }
        "GCVSpline" => {
            // OpenSim stores the half order m (degree 2m − 1); older files may say `degree`.
            let degree = match f.f64_opt("half_order")? {
                Some(m) => 2.0 * m - 1.0,
                None => f.f64_or("degree", 5.0)?,
            };
            if ![1.0, 3.0, 5.0, 7.0].contains(&degree) {
                return Err(f.err(format!("GCVSpline degree must be 1, 3, 5 or 7, found {degree}")));
            }
            let (x, y) = read_xy(f, (degree as usize).div_ceil(2))?;
            FunctionSpec::GcvSpline { degree: degree as u32, x, y }
        }
        "PiecewiseLinearFunction" => {
            let (x, y) = read_xy(f, 1)?;
            FunctionSpec::PiecewiseLinear { x, y }
        }
        "PolynomialFunction" => {
            let ce = f.req("coefficients")?;
            let c = ce.as_f64s()?;
            if c.is_empty() {
                return Err(ce.err("PolynomialFunction needs at least one coefficient"));
            }
            FunctionSpec::Polynomial { coefficients: c }
        }
        "MultiplierFunction" => {
            let inner = f.req("function")?;
            FunctionSpec::Multiplier { scale: f.f64_or("scale", 1.0)?, function: Box::new(read_function_in(&inner)?) }
        }
        other => return Err(f.err(format!("unsupported function class <{other}>"))),
    })
}

fn read_wrap_object(w: &El) -> Result<WrapObjectSpec> {
    let shape = match w.tag() {
        "WrapCylinder" => WrapShape::Cylinder { radius: positive(w, "radius")?, length: positive(w, "length")? },
        "WrapSphere" => WrapShape::Sphere { radius: positive(w, "radius")? },
        "WrapEllipsoid" => {
            let d = w.vec_opt::<3>("dimensions")?.ok_or_else(|| w.err("missing required element <dimensions>"))?;
            if d.iter().any(|&v| v <= 0.0) {
                return Err(w.err("ellipsoid dimensions must be positive"));
            }
            WrapShape::Ellipsoid { dimensions: d }
        }
        "WrapTorus" => WrapShape::Torus { inner_radius: positive(w, "inner_radius")?, outer_radius: positive(w, "outer_radius")? },
        other => return Err(w.err(format!("unsupported wrap object class <{other}>"))),
    };
    let quadrant = w.child_text("quadrant").unwrap_or("all").trim().to_string();
    let q = quadrant.to_ascii_lowercase();
    if !matches!(q.as_str(), "all" | "unassigned" | "+x" | "-x" | "+y" | "-y" | "+z" | "-z" | "x" | "y" | "z") {
        return Err(w.err(format!("unknown quadrant '{quadrant}'")));
    }
    Ok(WrapObjectSpec {
        name: w.name().to_string(),
        shape,
        xyz_body_rotation: w.vec3_or("xyz_body_rotation", [0.0; 3])?,
        translation: w.vec3_or("translation", [0.0; 3])?,
        quadrant,
        active: w.bool_or("active", true)?,
    })
}

fn read_muscle(f: &El, applies_force: bool) -> Result<MuscleSpec> {
    let class = match f.tag() {
        "Thelen2003Muscle" => MuscleClass::Thelen2003,
        "Millard2012EquilibriumMuscle" => MuscleClass::Millard2012Equilibrium,
        _ => MuscleClass::DeGrooteFregly2016,
    };
    let name = f.name().to_string();
    if name.is_empty() {
        return Err(f.err("muscle without a name"));
    }
    let pos = |tag: &str, d: f64| -> Result<f64> {
        let v = f.f64_or(tag, d)?;
        if v <= 0.0 {
            return Err(f.child(tag).unwrap_or_else(|| f.clone()).err(format!("must be positive, found {v}")));
        }
        Ok(v)
    };
    // OpenSim 4.6 property defaults per class.
    let (act, deact) = match class {
        MuscleClass::Thelen2003 => (0.015, 0.05),
        MuscleClass::Millard2012Equilibrium => (0.01, 0.04),
        MuscleClass::DeGrooteFregly2016 => (0.015, 0.06),
    };
    // A value that must be positive, located at its own element when given.
    let positive_at = |el: &El, tag: &str, d: f64| -> Result<f64> {
        let v = el.f64_or(tag, d)?;
        if v <= 0.0 {
            return Err(el.child(tag).unwrap_or_else(|| el.clone()).err(format!("must be positive, found {v}")));
        }
        Ok(v)
    };
    let non_negative = |tag: &str, d: f64| -> Result<f64> {
        let v = f.f64_or(tag, d)?;
        if v < 0.0 {
            return Err(f.child(tag).unwrap_or_else(|| f.clone()).err(format!("must not be negative, found {v}")));
        }
        Ok(v)
    };
    // Strains at one normalized force divide the curves' arguments
    // (Thelen 2003 eq. 1–2; De Groote et al. 2016 eq. S1–S2): 0 or negative
    // gives infinite or reversed forces.
    let curve_strain = |curve: &str, d: f64| -> Result<f64> {
        match f.child(curve) {
            Some(c) => positive_at(&c, "strain_at_one_norm_force", d),
            None => Ok(d),
        }
    };
    let (tendon_strain, passive_strain, damping, width) = match class {
        MuscleClass::Thelen2003 => (Some(pos("FmaxTendonStrain", 0.04)?), Some(pos("FmaxMuscleStrain", 0.6)?), None, None),
        MuscleClass::Millard2012Equilibrium => (
            Some(curve_strain("TendonForceLengthCurve", 0.049)?),
            Some(curve_strain("FiberForceLengthCurve", 0.7)?),
            Some(non_negative("fiber_damping", 0.1)?),
            None,
        ),
        MuscleClass::DeGrooteFregly2016 => (
            Some(pos("tendon_strain_at_one_norm_force", 0.049)?),
            Some(pos("passive_fiber_strain_at_one_norm_force", 0.6)?),
            Some(non_negative("fiber_damping", 0.0)?),
            Some(pos("active_force_width_scale", 1.0)?),
        ),
    };
    let pennation = f.f64_or("pennation_angle_at_optimal", 0.0)?;
    if !(0.0..std::f64::consts::FRAC_PI_2).contains(&pennation) {
        return Err(f
            .child("pennation_angle_at_optimal")
            .unwrap_or_else(|| f.clone())
            .err(format!("pennation_angle_at_optimal {pennation} is outside [0, pi/2)")));
    }
    // An activation is a fraction of the maximal excitation (OpenSim's
    // activation bounds are within [0, 1]); 5 would be read as a state
    // beyond every bound of the problem.
    let default_activation = f.f64_or("default_activation", if class == MuscleClass::DeGrooteFregly2016 { 0.5 } else { 0.05 })?;
    if !(0.0..=1.0).contains(&default_activation) {
        return Err(f
            .child("default_activation")
            .unwrap_or_else(|| f.clone())
            .err(format!("default_activation must be in [0, 1], found {default_activation}")));
    }
    Ok(MuscleSpec {
        name,
        class,
        applies_force,
        max_isometric_force: pos("max_isometric_force", 1000.0)?,
        optimal_fiber_length: pos("optimal_fiber_length", 0.1)?,
        tendon_slack_length: pos("tendon_slack_length", 0.2)?,
        pennation_angle_at_optimal: pennation,
        max_contraction_velocity: pos("max_contraction_velocity", 10.0)?,
        activation_time_constant: pos("activation_time_constant", act)?,
        deactivation_time_constant: pos("deactivation_time_constant", deact)?,
        tendon_strain_at_one_norm_force: tendon_strain,
        passive_fiber_strain_at_one_norm_force: passive_strain,
        fiber_damping: damping,
        active_force_width_scale: width,
        ignore_tendon_compliance: f.bool_or("ignore_tendon_compliance", false)?,
        default_activation,
        activation_dynamics_smoothing: match class {
            MuscleClass::DeGrooteFregly2016 => Some(pos("activation_dynamics_smoothing", 0.1)?),
            _ => None,
        },
        default_normalized_tendon_force: match class {
            MuscleClass::DeGrooteFregly2016 => Some(non_negative("default_normalized_tendon_force", 0.5)?),
            _ => None,
        },
        path: read_geometry_path(&f.req("GeometryPath")?)?,
    })
}

/// Path points keep the raw frame path in `frame.body` until `finish` resolves it.
fn read_geometry_path(g: &El) -> Result<GeometryPathSpec> {
    let mut points = Vec::new();
    let mut names = HashSet::new();
    let pps = g.req("PathPointSet")?;
    for p in pps.set_objects() {
        let name = p.name().to_string();
        if !name.is_empty() && !names.insert(name.clone()) {
            return Err(p.err(format!("duplicate path point name '{name}'")));
        }
        let frame_path = match p.child_text("socket_parent_frame") {
            Some(s) => s.to_string(),
            None => p.req("body")?.text().to_string(),
        };
        let location = p.vec3_or("location", [0.0; 3])?;
        let coord_of = |tag4: &str, tag3: &str| -> Option<String> {
            p.child_text(tag4).or_else(|| p.child_text(tag3)).map(|s| last_segment(s).to_string()).filter(|s| !s.is_empty())
        };
        let kind = match p.tag() {
            "PathPoint" => PathPointKind::Fixed { location },
            "ConditionalPathPoint" => {
                let coordinate =
                    coord_of("socket_coordinate", "coordinate").ok_or_else(|| p.err("conditional path point without a coordinate"))?;
                let range = p.vec_opt::<2>("range")?.ok_or_else(|| p.err("conditional path point without a range"))?;
                PathPointKind::Conditional { location, coordinate, range }
            }
            "MovingPathPoint" => {
                let comp = |loc: &str, c4: &str, c3: &str| -> Result<Option<(String, FunctionSpec)>> {
                    match p.child(loc) {
                        None => Ok(None),
                        Some(le) => {
                            let fun = read_function_in(&le)?;
                            let c = coord_of(c4, c3).ok_or_else(|| le.err("moving path point function without a coordinate"))?;
                            Ok(Some((c, fun)))
                        }
                    }
                };
                PathPointKind::Moving {
                    location,
                    x: comp("x_location", "socket_x_coordinate", "x_coordinate")?,
                    y: comp("y_location", "socket_y_coordinate", "y_coordinate")?,
                    z: comp("z_location", "socket_z_coordinate", "z_coordinate")?,
                }
            }
            other => return Err(p.err(format!("unsupported path point class <{other}>"))),
        };
        points.push(PathPointSpec { name, frame: FrameRef { body: frame_path, offsets: vec![] }, kind });
    }
    let mut wraps = Vec::new();
    if let Some(ws) = g.child("PathWrapSet") {
        for w in ws.set_objects() {
            if w.tag() != "PathWrap" {
                return Err(w.err(format!("unexpected <{}> in PathWrapSet", w.tag())));
            }
            let wrap_object = w
                .child_text("wrap_object")
                .or_else(|| w.child_text("socket_wrap_object"))
                .map(|s| last_segment(s).to_string())
                .ok_or_else(|| w.err("path wrap without a wrap object"))?;
            let method = match w.child_text("method").unwrap_or("hybrid").to_ascii_lowercase().as_str() {
                "hybrid" | "unassigned" => WrapMethod::Hybrid,
                "midpoint" => WrapMethod::Midpoint,
                "axial" => WrapMethod::Axial,
                other => return Err(w.err(format!("unknown wrap method '{other}'"))),
            };
            let range = match w.ints_opt("range")? {
                None => [-1, -1],
                Some(v) if v.len() == 2 => [v[0], v[1]],
                Some(_) => return Err(w.err("range needs 2 integers")),
            };
            wraps.push(PathWrapSpec { wrap_object, method, range });
        }
    }
    Ok(GeometryPathSpec { points, wraps })
}
