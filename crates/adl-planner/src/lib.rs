//! adl-planner: placeholder, filled in below.
