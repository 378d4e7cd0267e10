//! The degrees of freedom the seed compares ("Outcome measures"): hip flexion, hip adduction, hip
//! rotation, knee flexion and ankle dorsiflexion, per side, in clinical convention.

/// Left or right leg.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// The OpenSim coordinate suffix (`_l`, `_r`).
    pub fn suffix(self) -> &'static str {
        match self {
            Side::Left => "l",
            Side::Right => "r",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// Anatomical plane of a DOF: the seed averages agreement over sagittal and over non-sagittal DOFs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    Sagittal,
    NonSagittal,
}

/// One clinical DOF: the OpenSim coordinate it is read from and the sign turning the coordinate into
/// the clinical angle (gait2392 / PredSim family: `knee_angle` is negative in flexion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dof {
    /// Short key used in files: `hip_flexion`, `hip_adduction`, `hip_rotation`, `knee_flexion`, `ankle_dorsiflexion`.
    pub key: &'static str,
    /// Label for plots and tables.
    pub label: &'static str,
    /// Coordinate name without side suffix (`knee_angle` → `knee_angle_l`, `knee_angle_r`).
    pub coordinate: &'static str,
    /// Clinical angle = sign × coordinate (degrees).
    pub sign: f64,
    pub plane: Plane,
}

impl Dof {
    /// The coordinate name for one side, e.g. `hip_flexion_r`.
    pub fn coordinate_for(&self, side: Side) -> String {
        format!("{}_{}", self.coordinate, side.suffix())
    }
}

/// The seed's five DOFs (gait2392 / PredSim coordinate names). `knee_angle` is negative in flexion
/// in these models (range −120°…10°), so knee flexion is its negative; the others are positive in
/// flexion, adduction, internal rotation and dorsiflexion as in OpenSim.
pub const DOFS: [Dof; 5] = [
    Dof { key: "hip_flexion", label: "Hip flexion", coordinate: "hip_flexion", sign: 1.0, plane: Plane::Sagittal },
    Dof { key: "hip_adduction", label: "Hip adduction", coordinate: "hip_adduction", sign: 1.0, plane: Plane::NonSagittal },
    Dof { key: "hip_rotation", label: "Hip rotation", coordinate: "hip_rotation", sign: 1.0, plane: Plane::NonSagittal },
    Dof { key: "knee_flexion", label: "Knee flexion", coordinate: "knee_angle", sign: -1.0, plane: Plane::Sagittal },
    Dof { key: "ankle_dorsiflexion", label: "Ankle dorsiflexion", coordinate: "ankle_angle", sign: 1.0, plane: Plane::Sagittal },
];

/// Look a DOF up by key.
pub fn dof(key: &str) -> Option<&'static Dof> {
    DOFS.iter().find(|d| d.key == key)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinate_names_follow_opensim() {
        assert_eq!(dof("knee_flexion").unwrap().coordinate_for(Side::Right), "knee_angle_r");
        assert_eq!(dof("hip_adduction").unwrap().coordinate_for(Side::Left), "hip_adduction_l");
        assert!(dof("elbow").is_none());
    }
}
