//! Shared helpers of the workspace-level tests: locating and building the binaries and plugins.
