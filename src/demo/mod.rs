//! The bundled default data set (see `mjgrasp demo`).
