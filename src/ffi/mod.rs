//! The C ABIs of FMI 2.0 (`fmi2`) and FMI 3.0 (`fmi3`) over the one FMI layer, and what
//! they share: the registries of live components and FMU states, checked C strings and
//! arrays, and running a call on a component with its panics caught. The only `unsafe` code
//! of the library.
//!
//! A master holds opaque handles, never addresses of ours: a component or FMU state handle
//! is looked up in a registry before anything behind it is touched, so a freed, foreign or
//! made-up handle is refused instead of read (as a freed component's memory would be).
//!
//! A component is borrowed by one call at a time. A second call while one runs (from the
//! master's logger, which the running call is calling, or from another thread, which the
//! standards forbid) is refused with fmi2Error/fmi3Error, and one message to the logger
//! that names it; a refusal that comes while that message is being logged logs nothing, so
//! a logger that calls back on every message does not recurse. Freeing a component while a
//! call runs on it is deferred: the running call completes and returns its own status, and
//! the component is freed as it returns (fmi2FreeInstance and fmi3FreeInstance return
//! nothing to refuse with). A free from another thread while a call runs (which the
//! standards forbid) waits for the call to end, then frees.
//!
//! The usual call, on a live component nobody else uses, costs one locked instruction: a
//! compare-and-swap borrows it, and a plain store gives it back, because while a call holds
//! a component no other thread writes the slot's word (the registry's comment has the
//! argument). For a master that breaks the threading rules this is still sound; the costs
//! are a free from another thread that waits as long as the running call (forever, if that
//! call's logger waits for the freeing thread), and, once more than half a billion threads
//! have called into the library, a free from a thread that shares a tag with the one
//! running a call that may be lost (the instance is never freed).

pub mod fmi2;
pub mod fmi3;

use crate::layer::calls::{Call, Standard};
use crate::layer::component::{Component, Status};
use std::any::Any;
use std::cell::{Cell, UnsafeCell};
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU16, AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

pub(crate) type Handle = *mut c_void;

/// The master's logger, callable from any thread by shared reference: how a refused
/// reentrant or concurrent call reports itself while the instance's own logger is in use.
pub(crate) type RefusalLog = Box<dyn Fn(Status, &str, &str) + Send + Sync>;

/// What a refused call reads of an instance while another call borrows it. Shared, so that
/// a refusal logs through its own reference and counts as a reader of the entry only while
/// it copies this out, never across the master's logger.
struct Refusals {
    /// The standard whose instantiate function made the component; every call checks it.
    standard: Standard,
    log: RefusalLog,
    /// A refusal is being logged: a further one logs nothing.
    logging: AtomicBool,
}

/// A live instance, with what a refused call may read while another call borrows it.
struct Entry {
    /// Borrowed mutably by the one call that holds the slot busy, never otherwise.
    component: UnsafeCell<Box<dyn Component>>,
    refusals: Arc<Refusals>,
    /// Whether the instance logs errors now (FMI 3.0 logs nothing with logging off), as its
    /// last fmi*SetDebugLogging left it.
    logs_errors: AtomicBool,
    /// The call that holds the slot busy (an index into `Call::ALL`), for the refusal.
    running: AtomicU16,
}

// SAFETY: `component` is only reached through a `Borrow`, which holds the slot's busy bit,
// so by one thread at a time; every other field is immutable, atomic or Sync.
unsafe impl Sync for Entry {}

// --- The component registry ------------------------------------------------------------
//
// A slab of slots, found without a lock: a handle is (generation << 32) | (slot + 1). A
// slot's word holds its generation and its borrow state together, so one compare-and-swap
// checks that a handle is live and borrows its component; the generation moves on when the
// component is freed, so an old handle no longer matches. Slots live in chunks that are
// allocated once and never freed; only instantiation and freeing take the lock (for the
// free list).
//
// Why a call costs one locked instruction, and why that is sound:
//
// 1. While a slot is BUSY, only the thread that holds it writes its word. A refused call
//    counts itself in the slot's `readers`, not in the word; a free from another thread
//    waits until the slot is idle; a free from the holding thread itself (the master's
//    logger, inside the running call) sets FREE_PENDING, which that thread, being the same,
//    sees when the call returns. The word carries the holder's thread tag so that a free can
//    tell the two apart from the word alone. So the holder releases with a relaxed load
//    (still exactly what it wrote?) and a plain release store, which no write can come
//    between.
// 2. A refused call may read the entry only while counted in `readers` (which outlives any
//    entry: slots are never freed). It increments first, then re-reads the word; the freer
//    enters FREEING first, then waits for `readers` to be 0, all SeqCst. In the one order of
//    SeqCst operations, either the reader's re-read comes after FREEING (the reader sees it,
//    or the next generation, and leaves the entry alone), or the reader's increment comes
//    before the freer's read of the count (the freer waits, and the reader's decrement,
//    Release, happens before the free). The reader copies what it needs out (an `Arc` of
//    the logger) and leaves the count before it logs, so no wait spans a master's callback.
// 3. A tag is a number a thread takes on its first call; after 2^29 - 1 threads the numbers
//    repeat. Two threads with one tag break nothing but this: a free from one while the
//    other runs a call on that instance (which the standards forbid) may be set as pending
//    and then lost, so the instance is never freed. A thread that waits for another's call
//    to end waits as long as that call runs (a master that frees from one thread while its
//    logger, inside a call on another, waits for that thread deadlocks; it breaks the
//    standards' threading rules).

const CHUNK: usize = 1024;
const CHUNKS: usize = 1024;

/// Low bits of a slot's word: a call borrows the component.
const BUSY: u64 = 1;
/// A free came from the holding thread while the component was in use; the holder frees it
/// as it releases.
const FREE_PENDING: u64 = 2;
/// The component is being freed.
const FREEING: u64 = 4;
/// The holding thread's tag, from this bit to bit 31.
const TAG_SHIFT: u32 = 3;
const TAGS: u32 = (1 << (32 - TAG_SHIFT)) - 1;

struct Slot {
    word: AtomicU64,
    entry: AtomicPtr<Entry>,
    /// Refused calls reading `entry` now (module comment, point 2).
    readers: AtomicU32,
}

fn generation_of(word: u64) -> u32 {
    (word >> 32) as u32
}

fn tag_of(word: u64) -> u32 {
    (word as u32) >> TAG_SHIFT
}

/// This thread's tag, 1 to `TAGS` (module comment, point 3).
#[inline]
fn my_tag() -> u32 {
    thread_local! { static TAG: Cell<u32> = const { Cell::new(0) }; }
    static NEXT: AtomicU32 = AtomicU32::new(0);
    TAG.with(|t| match t.get() {
        0 => {
            let tag = NEXT.fetch_add(1, Ordering::Relaxed) % TAGS + 1;
            t.set(tag);
            tag
        }
        tag => tag,
    })
}

type Chunk = [Slot; CHUNK];

static TABLE: [AtomicPtr<Chunk>; CHUNKS] = [const { AtomicPtr::new(std::ptr::null_mut()) }; CHUNKS];

struct FreeList {
    free: Vec<u32>,
    next: u32,
}

static FREE: Mutex<FreeList> = Mutex::new(FreeList {
    free: Vec::new(),
    next: 0,
});

fn free_list() -> std::sync::MutexGuard<'static, FreeList> {
    FREE.lock().unwrap_or_else(|e| e.into_inner())
}

fn slot(index: u32) -> Option<&'static Slot> {
    let chunk = TABLE.get(index as usize / CHUNK)?.load(Ordering::Acquire);
    // SAFETY: a non-NULL chunk was leaked from a Box in `register` and is never freed.
    let chunk: &'static Chunk = unsafe { chunk.as_ref() }?;
    Some(&chunk[index as usize % CHUNK])
}

fn split(handle: Handle) -> Option<(u32, u32)> {
    let h = handle as usize as u64;
    let index = (h & 0xffff_ffff) as u32;
    let generation = (h >> 32) as u32;
    Some((index.checked_sub(1)?, generation))
}

/// Registers a new component, which logs its refused calls through `refusal_log`; NULL if
/// the table is full (a million live instances).
pub(crate) fn register(component: Box<dyn Component>, refusal_log: RefusalLog) -> Handle {
    let entry = Entry {
        refusals: Arc::new(Refusals {
            standard: component.standard(),
            log: refusal_log,
            logging: AtomicBool::new(false),
        }),
        logs_errors: AtomicBool::new(component.logs_errors()),
        component: UnsafeCell::new(component),
        running: AtomicU16::new(0),
    };
    let mut list = free_list();
    let index = match list.free.pop() {
        Some(i) => i,
        None => {
            let i = list.next;
            if i as usize >= CHUNK * CHUNKS {
                return std::ptr::null_mut();
            }
            let c = i as usize / CHUNK;
            if TABLE[c].load(Ordering::Acquire).is_null() {
                let chunk: Box<Chunk> = Box::new(std::array::from_fn(|_| Slot {
                    word: AtomicU64::new(1 << 32),
                    entry: AtomicPtr::new(std::ptr::null_mut()),
                    readers: AtomicU32::new(0),
                }));
                TABLE[c].store(Box::into_raw(chunk), Ordering::Release);
            }
            list.next += 1;
            i
        }
    };
    let s = slot(index).expect("the chunk was made above");
    s.entry
        .store(Box::into_raw(Box::new(entry)), Ordering::Release);
    let generation = generation_of(s.word.load(Ordering::Acquire));
    (((generation as u64) << 32) | (index as u64 + 1)) as usize as Handle
}

/// Why a handle gives no component.
enum Refused {
    /// Not a live component (NULL, made up, freed or being freed).
    NotLive,
    /// Live, but another call holds it: what its refusal logs.
    Busy(Refusal),
}

/// What a refused call copied out of the entry of the call that holds it.
struct Refusal {
    refusals: Arc<Refusals>,
    logs_errors: bool,
    running: u16,
}

/// The one call's exclusive borrow of a component; released on drop, also on unwinding,
/// and the component freed then if a free came meanwhile.
struct Borrow {
    slot: &'static Slot,
    index: u32,
    /// The word as this borrow wrote it: the handle's generation, BUSY and this thread's tag.
    busy: u64,
    entry: &'static Entry,
}

/// Borrows the component behind `handle` for one call. The usual case, a live component no
/// other call uses, is one compare-and-swap from the word of an idle slot of the handle's
/// generation; everything else is `borrow_contended`.
#[inline]
fn borrow(handle: Handle, call: Call) -> Result<Borrow, Refused> {
    let (index, generation) = split(handle).ok_or(Refused::NotLive)?;
    let s = slot(index).ok_or(Refused::NotLive)?;
    let idle = (generation as u64) << 32;
    let busy = idle | BUSY | (my_tag() as u64) << TAG_SHIFT;
    match s
        .word
        .compare_exchange(idle, busy, Ordering::Acquire, Ordering::Acquire)
    {
        Ok(_) => borrowed(s, index, busy, call),
        Err(word) => borrow_contended(s, index, busy, word, call),
    }
}

/// The borrow of a slot whose word this thread just set to `busy`; a made-up handle of a
/// slot that `register` is filling finds no entry and gives the slot back.
#[inline]
fn borrowed(s: &'static Slot, index: u32, busy: u64, call: Call) -> Result<Borrow, Refused> {
    let entry = s.entry.load(Ordering::Acquire);
    // SAFETY: the generation matched and the slot was idle, neither freed nor being freed,
    // and the busy bit now keeps it so: the entry is the live one `register` made, or NULL.
    match unsafe { entry.as_ref() } {
        Some(entry) => {
            entry.running.store(call as u16, Ordering::Relaxed);
            Ok(Borrow {
                slot: s,
                index,
                busy,
                entry,
            })
        }
        None => {
            // Nothing ran, so no free came: the word is still `busy`.
            s.word.store(busy & !(BUSY | tag_mask()), Ordering::Release);
            Err(Refused::NotLive)
        }
    }
}

const fn tag_mask() -> u64 {
    (TAGS as u64) << TAG_SHIFT
}

#[cold]
#[inline(never)]
fn borrow_contended(
    s: &'static Slot,
    index: u32,
    busy: u64,
    mut word: u64,
    call: Call,
) -> Result<Borrow, Refused> {
    let generation = generation_of(busy);
    loop {
        if generation_of(word) != generation || word & (FREE_PENDING | FREEING) != 0 {
            return Err(Refused::NotLive);
        }
        if word & BUSY == 0 {
            // Idle again (an idle word has no tag).
            match s
                .word
                .compare_exchange(word, busy, Ordering::Acquire, Ordering::Acquire)
            {
                Ok(_) => return borrowed(s, index, busy, call),
                Err(now) => {
                    word = now;
                    continue;
                }
            }
        }
        // Busy: read the entry as a counted reader (module comment, point 2).
        if s.readers.fetch_add(1, Ordering::SeqCst) >= u32::MAX / 2 {
            s.readers.fetch_sub(1, Ordering::Release);
            return Err(Refused::NotLive);
        }
        let now = s.word.load(Ordering::SeqCst);
        let refusal = if generation_of(now) != generation || now & (FREE_PENDING | FREEING) != 0 {
            Err(Refused::NotLive)
        } else if now & BUSY == 0 {
            Ok(None)
        } else {
            // SAFETY: counted in `readers` and seen live after that, so not freed until the
            // count drops; the entry of this generation, or NULL.
            match unsafe { s.entry.load(Ordering::Acquire).as_ref() } {
                None => Err(Refused::NotLive),
                Some(entry) => Ok(Some(Refusal {
                    refusals: Arc::clone(&entry.refusals),
                    logs_errors: entry.logs_errors.load(Ordering::Relaxed),
                    running: entry.running.load(Ordering::Relaxed),
                })),
            }
        };
        s.readers.fetch_sub(1, Ordering::Release);
        match refusal {
            Err(refused) => return Err(refused),
            Ok(Some(refusal)) => return Err(Refused::Busy(refusal)),
            Ok(None) => word = now,
        }
    }
}

impl Borrow {
    fn component(&mut self) -> &mut dyn Component {
        // SAFETY: the busy bit is this borrow's until it drops, so no other reference to the
        // component exists (see `Entry`).
        unsafe { &mut **self.entry.component.get() }
    }
}

impl Drop for Borrow {
    #[inline]
    fn drop(&mut self) {
        // Only this thread writes the word while it is busy (module comment, point 1), so
        // nothing comes between this load and the store.
        if self.slot.word.load(Ordering::Relaxed) == self.busy {
            let idle = self.busy & !(BUSY | tag_mask());
            self.slot.word.store(idle, Ordering::Release);
        } else {
            release_freeing(self.slot, self.index, self.busy);
        }
    }
}

/// The release of a borrow during which its own thread freed the component (FREE_PENDING,
/// the only other word it can find): frees it now.
#[cold]
#[inline(never)]
fn release_freeing(s: &'static Slot, index: u32, busy: u64) {
    debug_assert_eq!(s.word.load(Ordering::Relaxed), busy | FREE_PENDING);
    let freeing = (busy & !(BUSY | tag_mask())) | FREEING;
    s.word.swap(freeing, Ordering::SeqCst);
    free_slot(s, index, generation_of(busy));
}

/// Frees the component of a slot in state FREEING, once no refused call reads it, and the
/// FMU states it made, and opens the slot to the next instance.
fn free_slot(s: &'static Slot, index: u32, generation: u32) {
    while s.readers.load(Ordering::SeqCst) != 0 {
        std::thread::yield_now();
    }
    let entry = s.entry.swap(std::ptr::null_mut(), Ordering::AcqRel);
    // Wrapping past u32::MAX reuses old generations only after 4 billion frees of one slot.
    let next = generation.wrapping_add(1).max(1);
    s.word.store((next as u64) << 32, Ordering::Release);
    if !entry.is_null() {
        // SAFETY: made by Box::into_raw in `register`, taken out of the slot above, once; no
        // borrow holds it (FREEING was entered from idle, or by the borrow's own release)
        // and no reader (the count was 0 after FREEING).
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(entry) })));
    }
    free_states_of(((generation as u64) << 32 | (index as u64 + 1)) as usize as Handle);
    free_list().free.push(index);
}

/// Frees the component behind `handle` and the FMU states it made (later, if a call is
/// using it: see the module's documentation); false if it is none.
pub(crate) fn unregister(handle: Handle) -> bool {
    let Some((index, generation)) = split(handle) else {
        return false;
    };
    let Some(s) = slot(index) else { return false };
    let mut word = s.word.load(Ordering::Acquire);
    loop {
        if generation_of(word) != generation || word & (FREE_PENDING | FREEING) != 0 {
            return false;
        }
        if word & BUSY != 0 && tag_of(word) != my_tag() {
            // Another thread's call: wait for its end (module comment, points 1 and 3).
            std::thread::yield_now();
            word = s.word.load(Ordering::Acquire);
            continue;
        }
        // Idle, or busy with a call of this thread's, which is below on this stack.
        let (next, now) = if word & BUSY != 0 {
            (word | FREE_PENDING, false)
        } else {
            (word | FREEING, true)
        };
        match s
            .word
            .compare_exchange(word, next, Ordering::SeqCst, Ordering::Acquire)
        {
            Ok(_) => {
                if now {
                    free_slot(s, index, generation);
                }
                return true;
            }
            Err(w) => word = w,
        }
    }
}

/// Runs `f` on the component behind `handle`, catching panics; NULL, foreign or freed handles
/// and instances of the other standard get `error` without anything being touched, and a
/// component another call is using gets `error` with one message (module documentation).
/// Inlined into each exported function, where `standard` and `call` are constants.
#[inline(always)]
pub(crate) fn with(
    handle: Handle,
    standard: Standard,
    call: Call,
    f: impl FnOnce(&mut dyn Component) -> Status,
) -> Status {
    let mut borrowed = match borrow(handle, call) {
        Ok(b) => b,
        Err(Refused::NotLive) => return Status::Error,
        Err(Refused::Busy(refusal)) => return refuse_busy(&refusal, standard, call),
    };
    let entry = borrowed.entry;
    let component = borrowed.component();
    if entry.refusals.standard != standard {
        return component.refuse_as(
            call.name(standard),
            "the instance was made by the other FMI version's instantiate function",
        );
    }
    let status = match catch_unwind(AssertUnwindSafe(|| f(&mut *component))) {
        Ok(status) => status,
        Err(_) => {
            let _ = catch_unwind(AssertUnwindSafe(|| component.poison(call)));
            Status::Error
        }
    };
    if call == Call::SetDebugLogging {
        let logs = component.logs_errors();
        entry.logs_errors.store(logs, Ordering::Relaxed);
    }
    status
}

/// The refusal of a call on a component another call is using.
#[cold]
#[inline(never)]
fn refuse_busy(refusal: &Refusal, standard: Standard, call: Call) -> Status {
    let r = &refusal.refusals;
    if refusal.logs_errors && !r.logging.swap(true, Ordering::AcqRel) {
        let running = Call::ALL
            .get(refusal.running as usize)
            .map_or("another call", |c| c.name(r.standard));
        let message = format!(
            "{}: refused: {running} is running on this instance (the call came from the logger, or from another thread at the same time)",
            call.name(standard)
        );
        let _ = catch_unwind(AssertUnwindSafe(|| {
            (r.log)(Status::Error, "logStatusError", &message)
        }));
        r.logging.store(false, Ordering::Release);
    }
    Status::Error
}

/// The refusal of a NULL argument, which `what` names.
pub(crate) fn null_arg(s: &mut dyn Component, call: Call, what: &str) -> Status {
    s.refuse(call, &format!("{what} is NULL"))
}

/// fmi2CompletedIntegratorStep and fmi3CompletedIntegratorStep: the model's two answers go
/// to the master's Booleans (a C int in FMI 2.0, a byte in FMI 3.0).
///
/// # Safety
/// `enter_event_mode` and `terminate_simulation` are NULL or writable.
pub(crate) unsafe fn completed_integrator_step<B: From<bool>>(
    handle: Handle,
    standard: Standard,
    enter_event_mode: *mut B,
    terminate_simulation: *mut B,
) -> Status {
    const C: Call = Call::CompletedIntegratorStep;
    with(handle, standard, C, |s| {
        if enter_event_mode.is_null() || terminate_simulation.is_null() {
            return null_arg(s, C, "enterEventMode or terminateSimulation");
        }
        let (status, enter, terminate) = s.completed_integrator_step();
        if status <= Status::Warning {
            // SAFETY: non-NULL, the master's.
            unsafe {
                *enter_event_mode = B::from(enter);
                *terminate_simulation = B::from(terminate);
            }
        }
        status
    })
}

/// fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative (`call`) and
/// fmi3GetAdjointDerivative: the arrays, each with the length the master gives (FMI 2.0
/// implies the seed's and the result's), then the component's product.
///
/// # Safety
/// Each pointer is NULL or points to its length's valid elements (`out` writable).
pub(crate) unsafe fn derivative(
    handle: Handle,
    standard: Standard,
    call: Call,
    unknowns: (*const u32, usize),
    knowns: (*const u32, usize),
    seed: (*const f64, usize),
    out: (*mut f64, usize),
) -> Status {
    with(handle, standard, call, |s| {
        // SAFETY: the master's arrays, of the lengths it gives.
        let arrays = unsafe {
            (
                slice(unknowns.0, unknowns.1),
                slice(knowns.0, knowns.1),
                slice(seed.0, seed.1),
                slice_mut(out.0, out.1),
            )
        };
        match arrays {
            (Some(unknowns), Some(knowns), Some(seed), Some(out)) => {
                if call == Call::AdjointDerivative {
                    s.adjoint_derivative(unknowns, knowns, seed, out)
                } else {
                    s.directional_derivative(call, unknowns, knowns, seed, out)
                }
            }
            (None, ..) => null_arg(s, call, "the unknowns' value references"),
            (_, None, ..) => null_arg(s, call, "the knowns' value references"),
            (_, _, None, _) => null_arg(s, call, "the seed"),
            _ => null_arg(s, call, "the result array"),
        }
    })
}

// --- C strings and arrays --------------------------------------------------------------

/// # Safety
/// `p` is NULL or a NUL-terminated string.
pub(crate) unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the standard passes NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// A slice of `n` elements at `p`; `None` for NULL with n > 0.
///
/// # Safety
/// `p` points to `n` valid elements, or is NULL.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: the master promises n valid elements at p.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// As for [`slice`], for writing.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: as for `slice`, for writing.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

// --- The FMU state registry ------------------------------------------------------------

pub(crate) type BoxedState = Box<dyn Any + Send>;

/// Every FMU state this library handed out and not yet freed, with the component that made
/// it. The master holds an opaque handle, a number never handed out twice, not an address:
/// a state freed twice, used after its free or after its instance's, or a value that never
/// was a state is refused (nothing the master passes is dereferenced as a state), even where
/// the allocator reuses memory; and freeing an instance frees the states it made (FMI 2.0:
/// fmi2FreeInstance "frees all the allocated memory").
struct LiveStates {
    next: usize,
    states: Vec<(usize, usize, BoxedState)>,
}

static LIVE_STATES: Mutex<LiveStates> = Mutex::new(LiveStates {
    next: 1,
    states: Vec::new(),
});

fn live_states() -> std::sync::MutexGuard<'static, LiveStates> {
    LIVE_STATES.lock().unwrap_or_else(|e| e.into_inner())
}

/// Runs `f` on the live state behind `handle`; None if there is none. The state is taken out
/// of the registry while `f` runs and put back after, so the lock is not held across the
/// instance's work (whose logger may call into this library again).
pub(crate) fn with_state<R>(handle: Handle, f: impl FnOnce(&mut BoxedState) -> R) -> Option<R> {
    let entry = {
        let mut live = live_states();
        let i = live.states.iter().position(|e| e.0 == handle as usize)?;
        live.states.swap_remove(i)
    };
    // Put back on drop, so also if `f` panics (the caller catches it).
    struct PutBack(Option<(usize, usize, BoxedState)>);
    impl Drop for PutBack {
        fn drop(&mut self) {
            if let Some(entry) = self.0.take() {
                live_states().states.push(entry);
            }
        }
    }
    let mut held = PutBack(Some(entry));
    let (_, _, state) = held.0.as_mut()?;
    Some(f(state))
}

/// Hands a new state to the master, owned by component `c`.
pub(crate) fn hand_out(c: Handle, state: BoxedState) -> Handle {
    let mut live = live_states();
    let handle = live.next;
    live.next += 1;
    live.states.push((handle, c as usize, state));
    handle as Handle
}

/// Frees a live state; false (and nothing done) if `handle` is not one.
pub(crate) fn take_back(handle: Handle) -> bool {
    let mut live = live_states();
    match live.states.iter().position(|e| e.0 == handle as usize) {
        Some(i) => {
            let freed = live.states.swap_remove(i);
            drop(live);
            drop(freed);
            true
        }
        None => false,
    }
}

/// Frees every state component `c` made.
fn free_states_of(c: Handle) {
    let mine: Vec<_> = {
        let mut live = live_states();
        let (mine, rest) = std::mem::take(&mut live.states)
            .into_iter()
            .partition(|e| e.1 == c as usize);
        live.states = rest;
        mine
    };
    drop(mine);
}

pub(crate) const NOT_LIVE: &str =
    "FMUstate is not a live FMU state of this library (freed, of a freed instance, or never one)";

// --- The FMU-state calls, the same in both standards -----------------------------------

/// fmi2GetFMUstate / fmi3GetFMUState: a new state, or the live one at `*state` updated.
///
/// # Safety
/// `state` is NULL or writable.
pub(crate) unsafe fn get_fmu_state(c: Handle, standard: Standard, state: *mut Handle) -> Status {
    const C: Call = Call::GetFmuState;
    with(c, standard, C, |s| {
        if state.is_null() {
            return s.refuse(C, "FMUstate is NULL");
        }
        // SAFETY: non-NULL, the master's.
        let existing: Handle = unsafe { *state };
        if !existing.is_null() {
            return with_state(existing, |saved| s.update_state(&mut **saved))
                .unwrap_or_else(|| s.refuse(C, NOT_LIVE));
        }
        match s.get_state() {
            Ok(snapshot) => {
                // SAFETY: as above.
                unsafe { *state = hand_out(c, snapshot) };
                Status::Ok
            }
            Err(status) => status,
        }
    })
}

/// fmi2SetFMUstate / fmi3SetFMUState.
pub(crate) fn set_fmu_state(c: Handle, standard: Standard, state: Handle) -> Status {
    const C: Call = Call::SetFmuState;
    with(c, standard, C, |s| {
        if state.is_null() {
            return s.refuse(C, "FMUstate is NULL");
        }
        with_state(state, |saved| s.set_state(&**saved)).unwrap_or_else(|| s.refuse(C, NOT_LIVE))
    })
}

/// fmi2FreeFMUstate / fmi3FreeFMUState: NULL or a pointer to NULL is nothing to free.
///
/// # Safety
/// `state` is NULL or points to a handle.
pub(crate) unsafe fn free_fmu_state(c: Handle, standard: Standard, state: *mut Handle) -> Status {
    const C: Call = Call::FreeFmuState;
    with(c, standard, C, |s| {
        // SAFETY: checked for NULL first; the master's.
        if state.is_null() || unsafe { (*state).is_null() } {
            return Status::Ok;
        }
        if !take_back(unsafe { *state }) {
            return s.refuse(C, NOT_LIVE);
        }
        unsafe { *state = std::ptr::null_mut() };
        Status::Ok
    })
}

/// fmi2SerializedFMUstateSize / fmi3SerializedFMUStateSize.
///
/// # Safety
/// `size` is NULL or writable.
pub(crate) unsafe fn serialized_size(
    c: Handle,
    standard: Standard,
    state: Handle,
    size: *mut usize,
) -> Status {
    const C: Call = Call::SerializedFmuStateSize;
    with(c, standard, C, |s| {
        if state.is_null() || size.is_null() {
            return s.refuse(C, "FMUstate or size is NULL");
        }
        match with_state(state, |saved| s.serialize_state(&**saved)) {
            None => s.refuse(C, NOT_LIVE),
            Some(Ok(bytes)) => {
                // SAFETY: non-NULL, the master's.
                unsafe { *size = bytes.len() };
                Status::Ok
            }
            Some(Err(status)) => status,
        }
    })
}

/// fmi2SerializeFMUstate / fmi3SerializeFMUState: into `size` bytes at `bytes`.
///
/// # Safety
/// `bytes` holds `size` writable bytes, or is NULL.
pub(crate) unsafe fn serialize(
    c: Handle,
    standard: Standard,
    state: Handle,
    bytes: *mut u8,
    size: usize,
) -> Status {
    const C: Call = Call::SerializeFmuState;
    with(c, standard, C, |s| {
        if state.is_null() {
            return s.refuse(C, "FMUstate is NULL");
        }
        let data = match with_state(state, |saved| s.serialize_state(&**saved)) {
            None => return s.refuse(C, NOT_LIVE),
            Some(Ok(data)) => data,
            Some(Err(status)) => return status,
        };
        match unsafe { slice_mut(bytes, size) } {
            Some(out) if out.len() >= data.len() => {
                out[..data.len()].copy_from_slice(&data);
                Status::Ok
            }
            Some(_) => s.refuse(
                C,
                &format!("size = {size} is less than the {} bytes needed", data.len()),
            ),
            None => s.refuse(C, "serializedState is NULL"),
        }
    })
}

/// fmi2DeSerializeFMUstate / fmi3DeserializeFMUState: a live state passed in is reused
/// (freed and replaced); anything else there is the master's and left alone.
///
/// # Safety
/// `bytes` holds `size` bytes, or is NULL; `state` is NULL or writable.
pub(crate) unsafe fn deserialize(
    c: Handle,
    standard: Standard,
    bytes: *const u8,
    size: usize,
    state: *mut Handle,
) -> Status {
    const C: Call = Call::DeserializeFmuState;
    with(c, standard, C, |s| {
        let Some(data) = (unsafe { slice(bytes, size) }) else {
            return s.refuse(C, "serializedState is NULL");
        };
        if state.is_null() {
            return s.refuse(C, "FMUstate is NULL");
        }
        match s.deserialize_state(data) {
            Ok(snapshot) => {
                // SAFETY: non-NULL, the master's.
                unsafe {
                    if !(*state).is_null() {
                        take_back(*state);
                    }
                    *state = hand_out(c, snapshot);
                }
                Status::Ok
            }
            Err(status) => status,
        }
    })
}
