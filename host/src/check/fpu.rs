//! The floating-point control state a plugin call must leave as it found
//! it (rounding mode, exception masks, flush-to-zero), read on the
//! architectures physrc runs on.

/// An opaque snapshot of the control state; compare with `==`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Control(u64);

/// The current control state, or None where this architecture is not checked.
#[cfg(target_arch = "x86_64")]
pub fn control() -> Option<Control> {
    // MXCSR bits 0-5 are sticky exception flags that arithmetic sets
    // legitimately; only the control bits above them count.
    #[allow(deprecated)] // _mm_getcsr is the one stable way to read MXCSR
    // SAFETY: SSE is part of the x86_64 baseline.
    let mxcsr = unsafe { std::arch::x86_64::_mm_getcsr() } & !0x3f;
    let mut x87: u16 = 0;
    // SAFETY: fnstcw stores the 2-byte x87 control word at a valid address.
    unsafe {
        std::arch::asm!("fnstcw [{}]", in(reg) &mut x87, options(nostack, preserves_flags));
    }
    Some(Control(u64::from(mxcsr) | (u64::from(x87) << 32)))
}

#[cfg(target_arch = "aarch64")]
pub fn control() -> Option<Control> {
    let fpcr: u64;
    // SAFETY: reading FPCR has no side effects.
    unsafe { std::arch::asm!("mrs {}, fpcr", out(reg) fpcr, options(nomem, nostack)) };
    Some(Control(fpcr))
}

#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
pub fn control() -> Option<Control> {
    None
}

/// What changed between two snapshots, for a person.
pub fn describe(before: Control, after: Control) -> String {
    let mut parts = Vec::new();
    if cfg!(target_arch = "x86_64") {
        let (a, b) = (before.0 as u32, after.0 as u32);
        if a != b {
            let mut what = Vec::new();
            let rounding =
                |x: u32| ["to nearest", "down", "up", "toward zero"][((x >> 13) & 3) as usize];
            if (a ^ b) & 0x6000 != 0 {
                what.push(format!("rounding {} → {}", rounding(a), rounding(b)));
            }
            if (a ^ b) & 0x8000 != 0 {
                what.push(format!("flush-to-zero {}", on_off(b & 0x8000)));
            }
            if (a ^ b) & 0x40 != 0 {
                what.push(format!("denormals-are-zero {}", on_off(b & 0x40)));
            }
            if (a ^ b) & 0x1f80 != 0 {
                what.push("exception masks".to_string());
            }
            parts.push(format!("MXCSR {a:#06x} → {b:#06x} ({})", what.join(", ")));
        }
        let (a, b) = ((before.0 >> 32) as u16, (after.0 >> 32) as u16);
        if a != b {
            parts.push(format!("x87 control word {a:#06x} → {b:#06x}"));
        }
    } else {
        let (a, b) = (before.0, after.0);
        let mut what = Vec::new();
        let rounding =
            |x: u64| ["to nearest", "up", "down", "toward zero"][((x >> 22) & 3) as usize];
        if (a ^ b) & (3 << 22) != 0 {
            what.push(format!("rounding {} → {}", rounding(a), rounding(b)));
        }
        if (a ^ b) & (1 << 24) != 0 {
            what.push(format!("flush-to-zero {}", on_off((b >> 24 & 1) as u32)));
        }
        if (a ^ b) & (1 << 25) != 0 {
            what.push(format!("default NaN {}", on_off((b >> 25 & 1) as u32)));
        }
        parts.push(format!("FPCR {a:#x} → {b:#x} ({})", what.join(", ")));
    }
    parts.join("; ")
}

fn on_off(bit: u32) -> &'static str {
    if bit != 0 {
        "on"
    } else {
        "off"
    }
}
