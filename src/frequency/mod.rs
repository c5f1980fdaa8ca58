//! The impedance the robot renders over frequency: a known force on the tool (the
//! virtual hand of `[excitation]`, [`excitation`]) and the frequency response estimated
//! from the run's trace against it ([`frf`]: `frf.csv`, the Bode plot and the
//! "Frequency response" figures of the metrics contract).

pub mod excitation;
pub mod frf;
