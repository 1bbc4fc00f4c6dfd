//! The normalised PPF system (eq. 5-6) as a general [`nppf_engine::system::MechanicalSystem`].
