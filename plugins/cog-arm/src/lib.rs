//! `cog-arm`: the same arm with each section's mass lumped at its centre of
//! gravity (the cheaper variant). Physics lives in `physrc-arm`; this crate
//! only names the model.

physrc_arm::export_arm!(
    CogArm,
    physrc_arm::Model::Cog,
    "cog-arm",
    "Soft continuum arm, lumped centre-of-gravity masses",
    "The cc-arm kinematics, elasticity, damping and actuation, with each section's mass lumped \
     at its centre of gravity (self-terms optionally scaled by cog_beta). Same statics as \
     cc-arm, cheaper dynamics."
);
