// Builds the precompiled header (cmake/pch.h) that the other targets reuse.
