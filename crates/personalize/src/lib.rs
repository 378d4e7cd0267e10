//! Personalization of musculoskeletal models from a participant's clinical
//! data (seed, "Model personalization"): the participant file, the clinical
//! exam reader (.xlsx, .csv, .toml), the scaled reference model (eq. 4),
//! weakness from manual muscle testing (eq. 5), contractures (optimal fiber
//! lengths, eq. 6, limit-torque onsets), bony deformities (eq. 7) and the
//! eight models of the seed's Table 2 written as .osim files edited in place
//! plus `personalization.json`.

pub mod contracture;
pub mod deformity;
pub mod error;
pub mod exam;
pub mod names;
pub mod osim_edit;
pub mod output;
pub mod participant;
pub mod pipeline;
pub mod scaling;
pub mod tables;
pub mod torque;
pub mod weakness;

pub use error::PersonalizeError;
pub use exam::{read_exam, ClinicalExam, ExamError, ExamField, FieldKind, UnknownField};
pub use participant::{read_participant, Participant};
pub use pipeline::{known_exam_fields, personalize, Change, Options, Personalization, Variant, VARIANTS};
pub use tables::read_tables;
pub use weakness::{mmt_scale_factor, seed_muscle_groups, weakness_factors, MuscleGroup, Weakness, SEED_GROUPS};
