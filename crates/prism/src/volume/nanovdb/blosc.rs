//! A decoder for Blosc 1 chunks, the "BLOSC" codec of NanoVDB files (NanoVDB writes
//! one chunk per GiB of grid with LZ4, byte shuffle and a 4-byte type size).
//!
//! Chunk layout (Blosc's `README_CHUNK_FORMAT`): a 16-byte header (format version,
//! codec version, flags, type size, then `nbytes`, `blocksize`, `cbytes` as u32 LE),
//! unless memcpy'd a table of u32 block starts (from the chunk's start), and per block
//! one or `typesize` "splits", each a u32 compressed size and the codec's stream (a size
//! equal to the split's raw size means it is stored uncompressed). Byte shuffle
//! transposes each block into `typesize` byte planes.

use std::io::Read;

/// Flag bits of the header's third byte.
const DOSHUFFLE: u8 = 0x01;
const MEMCPYED: u8 = 0x02;
const DOBITSHUFFLE: u8 = 0x04;
const DONT_SPLIT: u8 = 0x10;
/// c-blosc's limits for splitting a block into per-byte streams.
const MAX_SPLITS: usize = 16;
const MIN_BUFFERSIZE: usize = 128;

/// Codec numbers in the flags' top three bits.
const CODEC_LZ4: u8 = 1;
const CODEC_ZLIB: u8 = 3;

/// A chunk's header fields.
#[derive(Clone, Copy, Debug)]
struct Header {
    flags: u8,
    typesize: usize,
    nbytes: usize,
    blocksize: usize,
    cbytes: usize,
}

fn u32_at(b: &[u8], off: usize) -> Result<usize, String> {
    b.get(off..off + 4)
        .map(|s| u32::from_le_bytes(s.try_into().unwrap()) as usize)
        .ok_or_else(|| format!("BLOSC chunk truncated at byte {off}"))
}

fn header(chunk: &[u8]) -> Result<Header, String> {
    if chunk.len() < 16 {
        return Err("BLOSC chunk shorter than its 16-byte header".into());
    }
    let version = chunk[0];
    if version == 0 || version > 4 {
        return Err(format!(
            "BLOSC chunk format version {version} (only Blosc 1 chunks are supported)"
        ));
    }
    Ok(Header {
        flags: chunk[2],
        typesize: chunk[3].max(1) as usize,
        nbytes: u32_at(chunk, 4)?,
        blocksize: u32_at(chunk, 8)?,
        cbytes: u32_at(chunk, 12)?,
    })
}

/// Decodes one chunk that must expand to exactly `expected` bytes; returns the bytes
/// and the chunk's compressed size (`cbytes`).
pub fn decompress_chunk(chunk: &[u8], expected: usize) -> Result<(Vec<u8>, usize), String> {
    let h = header(chunk)?;
    if h.nbytes != expected {
        return Err(format!(
            "BLOSC chunk holds {} bytes, expected {expected}",
            h.nbytes
        ));
    }
    if h.cbytes < 16 || h.cbytes > chunk.len() {
        return Err(format!(
            "BLOSC chunk claims {} compressed bytes but {} are present",
            h.cbytes,
            chunk.len()
        ));
    }
    let chunk = &chunk[..h.cbytes];
    if h.flags & MEMCPYED != 0 {
        let raw = chunk
            .get(16..16 + h.nbytes)
            .ok_or("BLOSC memcpy chunk truncated")?;
        return Ok((raw.to_vec(), h.cbytes));
    }
    if h.flags & DOBITSHUFFLE != 0 {
        return Err("BLOSC bit-shuffle filter".into());
    }
    if h.nbytes == 0 {
        return Ok((Vec::new(), h.cbytes));
    }
    if h.blocksize == 0 {
        return Err("BLOSC chunk with a zero block size".into());
    }
    let codec = h.flags >> 5;
    if codec != CODEC_LZ4 && codec != CODEC_ZLIB {
        let name = match codec {
            0 => "blosclz",
            2 => "snappy",
            4 => "zstd",
            _ => "unknown",
        };
        return Err(format!("BLOSC internal codec {codec} ({name})"));
    }
    let nblocks = h.nbytes.div_ceil(h.blocksize);
    // Each block needs its 4-byte start, so the count is bounded by the chunk size.
    if nblocks > (chunk.len() - 16) / 4 {
        return Err(format!(
            "BLOSC chunk lists {nblocks} blocks in {} bytes",
            chunk.len()
        ));
    }
    let mut out = vec![0u8; h.nbytes];
    let mut tmp = Vec::new();
    for j in 0..nblocks {
        let start = u32_at(chunk, 16 + 4 * j)?;
        let bsize = (h.nbytes - j * h.blocksize).min(h.blocksize);
        let leftover = bsize < h.blocksize;
        let dest = &mut out[j * h.blocksize..j * h.blocksize + bsize];
        let shuffle = h.flags & DOSHUFFLE != 0 && h.typesize > 1;
        // As c-blosc's blosc_d, including its rule from before the split flag existed.
        let nsplits = if h.flags & DONT_SPLIT == 0
            && h.typesize <= MAX_SPLITS
            && bsize / h.typesize >= MIN_BUFFERSIZE
            && !leftover
            && bsize % h.typesize == 0
        {
            h.typesize
        } else {
            1
        };
        tmp.clear();
        tmp.resize(bsize, 0);
        let target: &mut [u8] = if shuffle { &mut tmp } else { &mut *dest };
        let split_len = bsize / nsplits;
        let mut pos = start;
        for s in 0..nsplits {
            let csize = u32_at(chunk, pos)?;
            pos += 4;
            let src = chunk
                .get(pos..pos.saturating_add(csize))
                .ok_or_else(|| format!("BLOSC block {j} split {s} truncated"))?;
            pos += csize;
            let part = &mut target[s * split_len..(s + 1) * split_len];
            if csize == split_len {
                part.copy_from_slice(src);
            } else {
                decode_split(codec, src, part).map_err(|e| format!("BLOSC block {j}: {e}"))?;
            }
        }
        if shuffle {
            unshuffle(&tmp, dest, h.typesize);
        }
    }
    Ok((out, h.cbytes))
}

fn decode_split(codec: u8, src: &[u8], dst: &mut [u8]) -> Result<(), String> {
    let n = if codec == CODEC_LZ4 {
        lz4_flex::block::decompress_into(src, dst).map_err(|e| format!("LZ4: {e}"))?
    } else {
        let mut d = flate2::read::ZlibDecoder::new(src);
        let mut n = 0;
        while n < dst.len() {
            match d.read(&mut dst[n..]) {
                Ok(0) => break,
                Ok(k) => n += k,
                Err(e) => return Err(format!("zlib: {e}")),
            }
        }
        n
    };
    if n != dst.len() {
        return Err(format!("decoded {n} bytes, expected {}", dst.len()));
    }
    Ok(())
}

/// Undoes Blosc's byte shuffle: `src` holds byte plane `b` of all whole elements at
/// `b * n`, trailing bytes of a partial element are stored as they are.
fn unshuffle(src: &[u8], dst: &mut [u8], typesize: usize) {
    let n = src.len() / typesize;
    for i in 0..n {
        for b in 0..typesize {
            dst[i * typesize + b] = src[b * n + i];
        }
    }
    let tail = n * typesize;
    dst[tail..].copy_from_slice(&src[tail..]);
}

/// Byte shuffle (the inverse of `unshuffle`), for test fixtures.
#[cfg(test)]
pub fn shuffle(src: &[u8], typesize: usize) -> Vec<u8> {
    let n = src.len() / typesize;
    let mut dst = vec![0u8; src.len()];
    for i in 0..n {
        for b in 0..typesize {
            dst[b * n + i] = src[i * typesize + b];
        }
    }
    let tail = n * typesize;
    dst[tail..].copy_from_slice(&src[tail..]);
    dst
}

/// Encodes `data` as one Blosc 1 chunk with LZ4 and byte shuffle, split into
/// `typesize` streams per block or not, for test fixtures.
#[cfg(test)]
pub fn compress_chunk(data: &[u8], typesize: usize, blocksize: usize, split: bool) -> Vec<u8> {
    let nblocks = data.len().div_ceil(blocksize);
    let mut body = Vec::new();
    let mut starts = Vec::new();
    let head = 16 + 4 * nblocks;
    for j in 0..nblocks {
        let block = &data[j * blocksize..((j + 1) * blocksize).min(data.len())];
        starts.push((head + body.len()) as u32);
        let shuffled = shuffle(block, typesize);
        let leftover = block.len() < blocksize;
        let nsplits = if split && !leftover && block.len() / typesize >= MIN_BUFFERSIZE {
            typesize
        } else {
            1
        };
        let len = block.len() / nsplits;
        for s in 0..nsplits {
            let part = &shuffled[s * len..(s + 1) * len];
            let c = lz4_flex::block::compress(part);
            if c.len() >= part.len() {
                body.extend_from_slice(&(part.len() as u32).to_le_bytes());
                body.extend_from_slice(part);
            } else {
                body.extend_from_slice(&(c.len() as u32).to_le_bytes());
                body.extend_from_slice(&c);
            }
        }
    }
    let mut out = vec![
        2u8,
        1,
        DOSHUFFLE | (CODEC_LZ4 << 5) | if split { 0 } else { DONT_SPLIT },
    ];
    out.push(typesize as u8);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(&(blocksize as u32).to_le_bytes());
    let cbytes = head + body.len();
    out.extend_from_slice(&(cbytes as u32).to_le_bytes());
    for s in starts {
        out.extend_from_slice(&s.to_le_bytes());
    }
    out.extend_from_slice(&body);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize) -> Vec<u8> {
        (0..n / 4)
            .flat_map(|i| ((i % 37) as f32 * 0.25).to_le_bytes())
            .chain((0..n % 4).map(|i| i as u8 + 7))
            .collect()
    }

    #[test]
    fn shuffle_round_trips() {
        let d = sample(4 * 10 + 3);
        let s = shuffle(&d, 4);
        assert_ne!(s, d);
        let mut back = vec![0u8; d.len()];
        unshuffle(&s, &mut back, 4);
        assert_eq!(back, d);
    }

    #[test]
    fn chunks_round_trip_split_or_not() {
        for &(n, bs) in &[
            (10_000usize, 4096usize),
            (4096, 4096),
            (3, 64),
            (70_003, 1 << 14),
        ] {
            let d = sample(n);
            for split in [false, true] {
                let c = compress_chunk(&d, 4, bs, split);
                let (out, used) = decompress_chunk(&c, d.len()).unwrap();
                assert_eq!(out, d, "n {n} split {split}");
                assert_eq!(used, c.len());
            }
        }
    }

    #[test]
    fn corrupt_chunks_are_errors() {
        let d = sample(20_000);
        let c = compress_chunk(&d, 4, 4096, true);
        assert!(decompress_chunk(&c, d.len() + 1).is_err());
        for cut in [0, 5, 15, 16, 40, c.len() / 2, c.len() - 1] {
            assert!(decompress_chunk(&c[..cut], d.len()).is_err(), "cut {cut}");
        }
        let mut s = 7u32;
        for _ in 0..300 {
            let mut bad = c.clone();
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            let i = (s as usize >> 8) % bad.len();
            bad[i] ^= (s >> 3) as u8 | 1;
            // Must not panic; may or may not decode.
            let _ = decompress_chunk(&bad, d.len());
        }
        let mut bitshuffled = c.clone();
        bitshuffled[2] |= DOBITSHUFFLE;
        assert!(decompress_chunk(&bitshuffled, d.len())
            .unwrap_err()
            .contains("bit-shuffle"));
        let mut zstd = c;
        zstd[2] = (zstd[2] & 0x1f) | (4 << 5);
        assert!(decompress_chunk(&zstd, d.len())
            .unwrap_err()
            .contains("zstd"));
    }
}
