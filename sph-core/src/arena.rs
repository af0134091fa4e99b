//! Step memory for the arrays a step's blocks hold: taken from a part of
//! the simulation's kept scratch buffer while it has room, from the heap
//! otherwise.
//!
//! The non-pressure blocks hold their largest arrays (per-pair
//! coefficients, per-solid frames) from their construction to the end of
//! the solve, and the pressure solve then needs arrays about as large (its
//! pair scales). Taken from one kept buffer in turn, they cost the larger of
//! the two phases, and no step allocates or faults in their pages again
//! (docs/performance.md, "Memory"). An arena over no buffer
//! ([`StepArena::heap`]) serves tests and one-off products.
//!
//! An arena counts what it was asked for, on its buffer or not
//! ([`StepArena::needed`]), so that the owner of the buffer can size it for
//! the next step. Where memory comes from never changes a value.

use dyn_stack::{MemStack, StackReq};
use std::mem::MaybeUninit;
use std::ops::{Deref, DerefMut};

/// A bump allocator over a part of a scratch buffer; see the module
/// documentation.
pub struct StepArena<'a> {
    /// The buffer's room left (None: every array from the heap).
    stack: Option<&'a mut MemStack>,
    /// Everything asked for, in order, as the buffer would lay it out.
    needed: StackReq,
}

impl<'a> StepArena<'a> {
    /// An arena on `stack`: arrays are taken from it while it can hold them.
    pub fn new(stack: &'a mut MemStack) -> Self {
        Self {
            stack: Some(stack),
            needed: StackReq::EMPTY,
        }
    }

    /// An arena that takes every array from the heap.
    pub fn heap() -> StepArena<'static> {
        StepArena {
            stack: None,
            needed: StackReq::EMPTY,
        }
    }

    /// Room for `len` values of `T`, uninitialised: fill every slot of
    /// [`Uninit::slots`], then [`Uninit::assume_init`].
    pub fn uninit<T: Copy>(&mut self, len: usize) -> Uninit<'a, T> {
        let req = StackReq::new::<T>(len);
        self.needed = self.needed.and(req);
        match self.stack.take() {
            Some(stack) if stack.can_hold(req) => {
                let (slots, rest) = stack.make_uninit::<T>(len);
                self.stack = Some(rest);
                Uninit::Stack(slots)
            }
            stack => {
                self.stack = stack;
                Uninit::Heap(Vec::with_capacity(len))
            }
        }
    }

    /// The buffer's room left, for arrays that end before the arena's (an
    /// empty stack for an arena over no buffer).
    pub fn rest(self) -> &'a mut MemStack {
        self.stack.unwrap_or_else(|| MemStack::new(&mut []))
    }

    /// Everything this arena was asked for, as a request on a buffer (its
    /// own and the heap's arrays alike).
    pub fn needed(&self) -> StackReq {
        self.needed
    }
}

/// Room for an array from a [`StepArena`], not yet written.
pub enum Uninit<'a, T> {
    Stack(&'a mut [MaybeUninit<T>]),
    Heap(Vec<T>),
}

impl<'a, T: Copy> Uninit<'a, T> {
    /// The slots to write.
    pub fn slots(&mut self) -> &mut [MaybeUninit<T>] {
        match self {
            Uninit::Stack(slots) => slots,
            Uninit::Heap(vec) => {
                let len = vec.capacity();
                &mut vec.spare_capacity_mut()[..len]
            }
        }
    }

    /// The array, once written.
    ///
    /// # Safety
    ///
    /// Every slot of [`Uninit::slots`] must have been written.
    pub unsafe fn assume_init(self) -> Lent<'a, T> {
        match self {
            Uninit::Stack(slots) => {
                // SAFETY: `MaybeUninit<T>` has the layout of `T`, and the
                // caller wrote every slot.
                let values = unsafe {
                    std::slice::from_raw_parts_mut(slots.as_mut_ptr().cast::<T>(), slots.len())
                };
                Lent::Stack(values)
            }
            Uninit::Heap(mut vec) => {
                let len = vec.capacity();
                // SAFETY: the caller wrote all `len` slots of the capacity.
                unsafe { vec.set_len(len) };
                Lent::Heap(vec)
            }
        }
    }
}

/// An array held by a block: on a [`StepArena`]'s buffer for its lifetime
/// `'a`, or owned.
#[derive(Debug)]
pub enum Lent<'a, T> {
    Stack(&'a mut [T]),
    Heap(Vec<T>),
}

impl<T> Default for Lent<'_, T> {
    fn default() -> Self {
        Lent::Heap(Vec::new())
    }
}

impl<T> From<Vec<T>> for Lent<'_, T> {
    fn from(values: Vec<T>) -> Self {
        Lent::Heap(values)
    }
}

impl<T: Clone> Lent<'_, T> {
    /// The values as a vector of their own (a copy of lent ones).
    pub fn into_vec(self) -> Vec<T> {
        match self {
            Lent::Stack(values) => values.to_vec(),
            Lent::Heap(values) => values,
        }
    }
}

impl<T> Deref for Lent<'_, T> {
    type Target = [T];

    fn deref(&self) -> &[T] {
        match self {
            Lent::Stack(values) => values,
            Lent::Heap(values) => values,
        }
    }
}

impl<T> DerefMut for Lent<'_, T> {
    fn deref_mut(&mut self) -> &mut [T] {
        match self {
            Lent::Stack(values) => values,
            Lent::Heap(values) => values,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dyn_stack::MemBuffer;

    /// `len` values `f(0), f(1), ...` from `arena`.
    fn filled<'a>(
        arena: &mut StepArena<'a>,
        len: usize,
        f: impl Fn(usize) -> f64,
    ) -> Lent<'a, f64> {
        let mut room = arena.uninit(len);
        for (k, slot) in room.slots().iter_mut().enumerate() {
            slot.write(f(k));
        }
        // SAFETY: every slot was written above.
        unsafe { room.assume_init() }
    }

    #[test]
    fn arrays_come_from_the_buffer_while_it_has_room_then_from_the_heap() {
        let mut buffer = MemBuffer::new(StackReq::new::<f64>(10));
        let mut arena = StepArena::new(MemStack::new(&mut buffer));
        let first = filled(&mut arena, 6, |k| k as f64);
        let second = filled(&mut arena, 6, |k| 10.0 + k as f64);
        assert!(matches!(first, Lent::Stack(_)));
        assert!(matches!(second, Lent::Heap(_)));
        assert_eq!(&first[..], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(second[5], 15.0);
        // A buffer sized by what was asked holds both.
        let mut sized = MemBuffer::new(arena.needed());
        let mut arena = StepArena::new(MemStack::new(&mut sized));
        let a = filled(&mut arena, 6, |k| k as f64);
        let b = filled(&mut arena, 6, |k| k as f64);
        assert!(matches!((&a, &b), (Lent::Stack(_), Lent::Stack(_))));
        assert_eq!(a[..], b[..]);
    }

    #[test]
    fn a_heap_arena_owns_every_array() {
        let mut arena = StepArena::heap();
        let values = filled(&mut arena, 3, |k| k as f64 * 2.0);
        assert!(matches!(values, Lent::Heap(_)));
        assert_eq!(&values[..], &[0.0, 2.0, 4.0]);
        assert_eq!(arena.needed(), StackReq::new::<f64>(3));
    }
}
