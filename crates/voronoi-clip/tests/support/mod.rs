pub mod convex;
