//! ferrobase's fuzz targets: [`targets`] holds one function per target (what each checks is
//! written there); [`alloc`] the counting allocator that bounds what one input may allocate.

pub mod alloc;
pub mod targets;

#[global_allocator]
static ALLOC: alloc::Counting = alloc::Counting;
