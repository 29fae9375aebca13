"""The compiled C core (shared_c through cffi) and the numpy <-> C helpers the bindings share."""
