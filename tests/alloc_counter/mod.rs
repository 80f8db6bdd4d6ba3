//! The counting global allocator of the zero-allocation tests, installed in
//! this test binary: include it with `mod alloc_counter;` in a test binary of
//! its own, then measure with [`allocations_in`]. The allocator itself is
//! `aphri_testkit::CountingAllocator`, shared with the crates' tests.
#![allow(dead_code)]

pub use aphri_testkit::allocations_in;

#[global_allocator]
static GLOBAL: aphri_testkit::CountingAllocator = aphri_testkit::CountingAllocator;
