//! `sim-report`: learn skills on sampled tasks, cross-evaluate, summarise. Placeholder.
