//! Fuzz the snapshot loader: any bytes either load or give an error, never a panic; a loaded
//! policy evaluates to finite, in-bounds actions. Half the inputs are taken as payloads and
//! framed with a valid header and CRC, so that mutations reach the payload's validators (the
//! spatial index included) instead of stopping at the checksum.
#![no_main]

use lawer_runtime::Policy;
use libfuzzer_sys::fuzz_target;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

fn check(bytes: &[u8]) {
    if let Ok(p) = Policy::<2, 1>::load(bytes) {
        for s in [[0.5f32, -1.0], [3.0, 9.0], [-1e30, 1e30]] {
            if let Ok(out) = p.evaluate(&s) {
                let (lo, hi) = (p.params().action_low[0], p.params().action_high[0]);
                assert!(out.mean[0] >= lo && out.mean[0] <= hi);
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    match data.split_first() {
        Some((0, payload)) => {
            let mut b = b"LAWR".to_vec();
            b.extend_from_slice(&2u16.to_le_bytes());
            b.extend_from_slice(&0u16.to_le_bytes());
            b.extend_from_slice(&(payload.len() as u32).to_le_bytes());
            b.extend_from_slice(payload);
            let c = CRC.checksum(&b);
            b.extend_from_slice(&c.to_le_bytes());
            check(&b);
        }
        _ => check(data),
    }
});
