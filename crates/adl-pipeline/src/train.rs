//! Training the precondition model from a data set directory. Placeholder.
