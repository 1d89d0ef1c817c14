//! `arm`: one plugin library exporting both arm components, `cc-arm` (mass
//! spread along each section's arc, as in the paper) and `cog-arm` (mass
//! lumped at each section's centre of gravity). Physics and the variable
//! tables live in `physrc-arm`; this crate only exports them.

physrc_arm::export_arms!();
