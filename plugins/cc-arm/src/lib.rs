//! `cc-arm`: the pneumatic multisection soft continuum arm with
//! constant-curvature kinematics and integral-Lagrangian dynamics (mass
//! spread along each section's arc), as in the paper. Physics lives in
//! `physrc-arm`; this crate only names the model.

physrc_arm::export_arm!(
    CcArm,
    physrc_arm::Model::Integral,
    "cc-arm",
    "Soft continuum arm, integral-Lagrangian",
    "Three-section pneumatic soft continuum arm hanging from a fixed base: constant-curvature \
     sections, mass distributed along each arc (M and Coriolis terms by Gauss-Legendre \
     quadrature), linear PMA stiffness and damping, pressure dead zone and saturation. \
     Inputs are the PMA gauge pressures (Pa); outputs the tip of every section in the base frame."
);
