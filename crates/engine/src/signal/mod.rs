//! Signal processing of sampled responses (to be filled).
