//! The random stream of a particle filter: one ChaCha8 generator (seeded per filter from
//! the robot seed), read 512 32-bit words at a time into a buffer, and every draw the
//! filters make from it: uniform `f64` in `[0, 1)`, uniform integers below `n`, and
//! standard normals, one at a time or a whole column at once ([`Stream::fill_normal`]).
//!
//! **Normals: the Ziggurat method** in Doornik's ZIGNOR form (J. A. Doornik, *An Improved
//! Ziggurat Method to Generate Normal Random Samples*, 2005), the algorithm of
//! `rand_distr`'s `StandardNormal`: 256 layers of equal area `V`, one **32-bit** word per
//! try (its low 8 bits pick the layer `i`, its high 24 bits a uniform `u ∈ [−1, 1)` on a
//! grid of 2⁻²³; `rand_distr` spends a 64-bit word, 52 bits of it on `u`), `x = u·Xᵢ`
//! accepted at once when `|x| < Xᵢ₊₁` (98.5 % of tries: a multiply, a compare and two
//! table loads); otherwise the wedge test `Fᵢ₊₁ + (Fᵢ − Fᵢ₊₁)·U < exp(−x²/2)` with one more
//! uniform, and for the base layer Marsaglia's tail method (`x = ln U₁ / R`, `y = ln U₂`
//! until `−2y ≥ x²`, then `±(R − x)`). Exact in distribution up to the resolution of
//! `u`: a draw is a multiple of `2⁻²³·Xᵢ` (below 5e-7 standard deviations; the wedge and
//! tail uniforms keep 53 and 52 bits). A 32-bit try halves the generator output per
//! normal: the ChaCha8 block function was half of a motion step's cost with 64-bit tries.
//!
//! Deterministic everywhere: the tables are built once from `R` and `V` with `libm`, the
//! wedge test's `exp` is [`crate::fastmath::exp_neg_half_bits`] (plain arithmetic,
//! relative error below 5e-14) and the tail's `ln` is `libm::log` (`rand_distr` calls the
//! platform's `exp` and `ln` there). The buffer holds ChaCha8's 32-bit output words
//! (`ChaCha8Rng`'s words, the same on every machine: the cipher is computed here, eight
//! blocks side by side in AVX2 or AVX-512 registers where the CPU has them,
//! [`chacha8_chunk`], and tested word for word against `rand_chacha`). A normal's first try takes one word, a
//! uniform or an integer two (a 64-bit word, the first one low); the Ziggurat's rare paths
//! take theirs straight from the generator (so that a run of the buffer can be tried in
//! one pass first): a filter's draws are one reproducible sequence, same seed and same
//! calls ⇒ same values.

use std::sync::OnceLock;

/// 32-bit words per refill of the buffer.
const BLOCK: usize = 512;

/// Layers of the Ziggurat.
const LAYERS: usize = 256;
/// `R`: the right edge of the base layer (Doornik 2005, 256 layers).
const ZIG_R: f64 = 3.654_152_885_361_009;
/// `V`: the area of each layer.
const ZIG_V: f64 = 0.004_928_673_233_99;

/// The Ziggurat's tables: `x[i]` the layer edges (`x[0] = V/f(R)`, the base layer's
/// width as a rectangle, `x[1] = R`, …, `x[256] = 0`) and `f[i] = exp(−x[i]²/2)`.
#[derive(Debug)]
pub(crate) struct Zig {
    pub x: [f64; LAYERS + 1],
    pub f: [f64; LAYERS + 1],
    /// `(x[i], x[i + 1])`: a layer's width and the next one's, the two values the
    /// rectangle test reads, side by side (one 16-byte load).
    pub pairs: [[f64; 2]; LAYERS],
}

fn pdf(x: f64) -> f64 {
    libm::exp(-x * x / 2.0)
}

/// The tables, built on first use (the recurrence `x[i+1] = √(−2 ln(V/x[i] + f(x[i])))`).
pub(crate) fn zig() -> &'static Zig {
    static TABLES: OnceLock<Zig> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut x = [0.0; LAYERS + 1];
        x[0] = ZIG_V / pdf(ZIG_R);
        x[1] = ZIG_R;
        for i in 2..LAYERS {
            x[i] = libm::sqrt(-2.0 * libm::log(ZIG_V / x[i - 1] + pdf(x[i - 1])));
        }
        x[LAYERS] = 0.0;
        let mut f = [0.0; LAYERS + 1];
        for (fi, &xi) in f.iter_mut().zip(&x) {
            *fi = pdf(xi);
        }
        let pairs = std::array::from_fn(|i| [x[i], x[i + 1]]);
        Zig { x, f, pairs }
    })
}

/// ChaCha's constant row ("expand 32-byte k").
const SIGMA: [u32; 4] = [0x6170_7865, 0x3320_646e, 0x7962_2d32, 0x6b20_6574];

/// ChaCha blocks (16 words each) per keystream chunk: eight, one per lane of a 256-bit
/// vector of 32-bit words.
const CHUNK_BLOCKS: usize = 8;

/// Words per keystream chunk.
const CORE_WORDS: usize = 16 * CHUNK_BLOCKS;

/// The ChaCha8 keystream (ChaCha with eight rounds, a 64-bit block counter in words 12 and
/// 13 and the nonce words 14 and 15 zero: `rand_chacha::ChaCha8Rng`'s cipher, its stream
/// 0) of the [`CHUNK_BLOCKS`] blocks from block `pos`, block after block: the words
/// `16·pos …` of `ChaCha8Rng`'s sequence for the seed `key` (its 32 bytes as
/// little-endian words). With AVX2 the eight blocks run side by side, one per vector lane
/// ([`chacha8_lanes`]; with AVX-512 its rotations are single instructions), else one at a
/// time ([`chacha8_block`]): the same wrapping additions, XORs and rotations, so the same
/// words.
fn chacha8_chunk(key: &[u32; 8], pos: u64, out: &mut [u32; CORE_WORDS]) {
    #[cfg(target_arch = "x86_64")]
    {
        use crate::fastmath::{Level, widest_level};
        let widest = widest_level();
        if widest >= Level::V4
            && let Some(simd) = pulp::x86::V4::try_new()
        {
            return simd.vectorize(
                #[inline(always)]
                || chacha8_lanes(*simd, RotAvx512(simd), key, pos, out),
            );
        }
        if widest >= Level::V3
            && let Some(simd) = pulp::x86::V3::try_new()
        {
            return simd.vectorize(
                #[inline(always)]
                || chacha8_lanes(simd, RotAvx2::new(simd), key, pos, out),
            );
        }
    }
    for (b, block) in out.as_chunks_mut::<16>().0.iter_mut().enumerate() {
        chacha8_block(key, pos.wrapping_add(b as u64), block);
    }
}

/// ChaCha's quarter round on the words `a`, `b`, `c`, `d` of `x`.
#[inline(always)]
fn quarter_round(x: &mut [u32; 16], a: usize, b: usize, c: usize, d: usize) {
    x[a] = x[a].wrapping_add(x[b]);
    x[d] = (x[d] ^ x[a]).rotate_left(16);
    x[c] = x[c].wrapping_add(x[d]);
    x[b] = (x[b] ^ x[c]).rotate_left(12);
    x[a] = x[a].wrapping_add(x[b]);
    x[d] = (x[d] ^ x[a]).rotate_left(8);
    x[c] = x[c].wrapping_add(x[d]);
    x[b] = (x[b] ^ x[c]).rotate_left(7);
}

/// One ChaCha8 block, block `pos` (the portable form of [`chacha8_chunk`]).
#[inline(always)]
fn chacha8_block(key: &[u32; 8], pos: u64, out: &mut [u32; 16]) {
    let mut init = [0u32; 16];
    init[..4].copy_from_slice(&SIGMA);
    init[4..12].copy_from_slice(key);
    init[12] = pos as u32;
    init[13] = (pos >> 32) as u32;
    let mut x = init;
    for _ in 0..4 {
        quarter_round(&mut x, 0, 4, 8, 12);
        quarter_round(&mut x, 1, 5, 9, 13);
        quarter_round(&mut x, 2, 6, 10, 14);
        quarter_round(&mut x, 3, 7, 11, 15);
        quarter_round(&mut x, 0, 5, 10, 15);
        quarter_round(&mut x, 1, 6, 11, 12);
        quarter_round(&mut x, 2, 7, 8, 13);
        quarter_round(&mut x, 3, 4, 9, 14);
    }
    for (o, (&v, &i)) in out.iter_mut().zip(x.iter().zip(&init)) {
        *o = v.wrapping_add(i);
    }
}

/// The four rotations of ChaCha's quarter round on eight 32-bit lanes.
#[cfg(target_arch = "x86_64")]
trait Rotations: Copy {
    fn r16(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i;
    fn r12(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i;
    fn r8(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i;
    fn r7(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i;
}

/// [`Rotations`] with AVX2: by 16 and 8 a byte shuffle, by 12 and 7 two shifts and an OR.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct RotAvx2 {
    simd: pulp::x86::V3,
    by16: core::arch::x86_64::__m256i,
    by8: core::arch::x86_64::__m256i,
}

#[cfg(target_arch = "x86_64")]
impl RotAvx2 {
    #[inline(always)]
    fn new(simd: pulp::x86::V3) -> RotAvx2 {
        // the byte order of each 32-bit word rotated left by 16 and by 8 bits
        let by16: [u8; 32] = std::array::from_fn(|i| (i & !3 | (i + 2) & 3) as u8);
        let by8: [u8; 32] = std::array::from_fn(|i| (i & !3 | (i + 3) & 3) as u8);
        RotAvx2 {
            simd,
            by16: pulp::cast(by16),
            by8: pulp::cast(by8),
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Rotations for RotAvx2 {
    #[inline(always)]
    fn r16(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        self.simd.avx2._mm256_shuffle_epi8(x, self.by16)
    }
    #[inline(always)]
    fn r12(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        let a = self.simd.avx2;
        a._mm256_or_si256(a._mm256_slli_epi32::<12>(x), a._mm256_srli_epi32::<20>(x))
    }
    #[inline(always)]
    fn r8(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        self.simd.avx2._mm256_shuffle_epi8(x, self.by8)
    }
    #[inline(always)]
    fn r7(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        let a = self.simd.avx2;
        a._mm256_or_si256(a._mm256_slli_epi32::<7>(x), a._mm256_srli_epi32::<25>(x))
    }
}

/// [`Rotations`] with AVX-512 (VL): one rotate instruction each.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct RotAvx512(pulp::x86::V4);

#[cfg(target_arch = "x86_64")]
impl Rotations for RotAvx512 {
    #[inline(always)]
    fn r16(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        self.0.avx512f._mm256_rol_epi32::<16>(x)
    }
    #[inline(always)]
    fn r12(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        self.0.avx512f._mm256_rol_epi32::<12>(x)
    }
    #[inline(always)]
    fn r8(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        self.0.avx512f._mm256_rol_epi32::<8>(x)
    }
    #[inline(always)]
    fn r7(self, x: core::arch::x86_64::__m256i) -> core::arch::x86_64::__m256i {
        self.0.avx512f._mm256_rol_epi32::<7>(x)
    }
}

/// [`chacha8_chunk`] with the eight blocks side by side: vector `j` holds word `j` of every
/// block (block `b` in lane `b`), the rounds run on the sixteen vectors, and two 8 × 8
/// transposes (unpacks of 32- and 64-bit words, then 128-bit halves) put each block's words
/// back in order for the stores.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn chacha8_lanes(
    simd: pulp::x86::V3,
    rot: impl Rotations,
    key: &[u32; 8],
    pos: u64,
    out: &mut [u32; CORE_WORDS],
) {
    let (avx, avx2) = (simd.avx, simd.avx2);
    // the initial state, word j of every block in vector j (the counter per block)
    let mut words = [0u32; 16];
    words[..4].copy_from_slice(&SIGMA);
    words[4..12].copy_from_slice(key);
    let mut init = [avx._mm256_setzero_si256(); 16];
    for (v, &w) in init.iter_mut().zip(&words) {
        *v = pulp::cast([w; CHUNK_BLOCKS]);
    }
    let lo: [u32; CHUNK_BLOCKS] = std::array::from_fn(|b| pos.wrapping_add(b as u64) as u32);
    let hi: [u32; CHUNK_BLOCKS] =
        std::array::from_fn(|b| (pos.wrapping_add(b as u64) >> 32) as u32);
    init[12] = pulp::cast(lo);
    init[13] = pulp::cast(hi);
    let mut x = init;
    // (a macro, not a closure: a closure would not inherit the vector instructions)
    macro_rules! qr {
        ($a:literal, $b:literal, $c:literal, $d:literal) => {
            x[$a] = avx2._mm256_add_epi32(x[$a], x[$b]);
            x[$d] = rot.r16(avx2._mm256_xor_si256(x[$d], x[$a]));
            x[$c] = avx2._mm256_add_epi32(x[$c], x[$d]);
            x[$b] = rot.r12(avx2._mm256_xor_si256(x[$b], x[$c]));
            x[$a] = avx2._mm256_add_epi32(x[$a], x[$b]);
            x[$d] = rot.r8(avx2._mm256_xor_si256(x[$d], x[$a]));
            x[$c] = avx2._mm256_add_epi32(x[$c], x[$d]);
            x[$b] = rot.r7(avx2._mm256_xor_si256(x[$b], x[$c]));
        };
    }
    for _ in 0..4 {
        qr!(0, 4, 8, 12);
        qr!(1, 5, 9, 13);
        qr!(2, 6, 10, 14);
        qr!(3, 7, 11, 15);
        qr!(0, 5, 10, 15);
        qr!(1, 6, 11, 12);
        qr!(2, 7, 8, 13);
        qr!(3, 4, 9, 14);
    }
    for (v, &i) in x.iter_mut().zip(&init) {
        *v = avx2._mm256_add_epi32(*v, i);
    }
    let blocks = out.as_chunks_mut::<8>().0;
    for half in 0..2 {
        let r = &x[8 * half..8 * half + 8];
        // t: pairs of rows interleaved by 32-bit words, u: quadruples of rows by 64-bit
        // words; u[k] (u[4 + k]) holds words 0–3 (4–7) of block k in its low half and of
        // block k + 4 in its high half
        let t = [
            avx2._mm256_unpacklo_epi32(r[0], r[1]),
            avx2._mm256_unpackhi_epi32(r[0], r[1]),
            avx2._mm256_unpacklo_epi32(r[2], r[3]),
            avx2._mm256_unpackhi_epi32(r[2], r[3]),
            avx2._mm256_unpacklo_epi32(r[4], r[5]),
            avx2._mm256_unpackhi_epi32(r[4], r[5]),
            avx2._mm256_unpacklo_epi32(r[6], r[7]),
            avx2._mm256_unpackhi_epi32(r[6], r[7]),
        ];
        let u = [
            avx2._mm256_unpacklo_epi64(t[0], t[2]),
            avx2._mm256_unpackhi_epi64(t[0], t[2]),
            avx2._mm256_unpacklo_epi64(t[1], t[3]),
            avx2._mm256_unpackhi_epi64(t[1], t[3]),
            avx2._mm256_unpacklo_epi64(t[4], t[6]),
            avx2._mm256_unpackhi_epi64(t[4], t[6]),
            avx2._mm256_unpacklo_epi64(t[5], t[7]),
            avx2._mm256_unpackhi_epi64(t[5], t[7]),
        ];
        for k in 0..4 {
            let (a, b) = (u[k], u[4 + k]);
            blocks[2 * k + half] = pulp::cast(avx2._mm256_permute2x128_si256::<0x20>(a, b));
            blocks[2 * (k + 4) + half] = pulp::cast(avx2._mm256_permute2x128_si256::<0x31>(a, b));
        }
    }
}

/// The ChaCha8 word sequence (`rand_chacha::ChaCha8Rng`'s, word for word: the key, the
/// next block's number, and the last chunk of [`chacha8_chunk`] with the count of its words
/// used), read either a word at a time or 512 words at once into the stream's buffer,
/// where whole chunks are written in place.
#[derive(Clone)]
struct Words {
    key: [u32; 8],
    /// The block the next chunk starts with.
    pos: u64,
    last: Box<[u32; CORE_WORDS]>,
    /// Words of `last` used (`CORE_WORDS`: none left).
    used: usize,
}

impl Words {
    fn new(seed: [u8; 32]) -> Words {
        Words {
            key: std::array::from_fn(|i| {
                u32::from_le_bytes([
                    seed[4 * i],
                    seed[4 * i + 1],
                    seed[4 * i + 2],
                    seed[4 * i + 3],
                ])
            }),
            pos: 0,
            last: Box::new([0; CORE_WORDS]),
            used: CORE_WORDS,
        }
    }

    /// The next chunk of the keystream into `out`.
    #[inline]
    fn generate(key: &[u32; 8], pos: &mut u64, out: &mut [u32; CORE_WORDS]) {
        chacha8_chunk(key, *pos, out);
        *pos = pos.wrapping_add(CHUNK_BLOCKS as u64);
    }

    /// The next word.
    #[inline]
    fn next_u32(&mut self) -> u32 {
        if self.used >= CORE_WORDS {
            Words::generate(&self.key, &mut self.pos, &mut self.last);
            self.used = 0;
        }
        let w = self.last[self.used];
        self.used += 1;
        w
    }

    /// The next two words, the first one low (`ChaCha8Rng::next_u64`).
    #[inline]
    fn next_u64(&mut self) -> u64 {
        let lo = self.next_u32() as u64;
        let hi = self.next_u32() as u64;
        lo | hi << 32
    }

    /// The next `out.len()` words into `out`: what is left of the last chunk, then whole
    /// chunks written in place, then the start of one more.
    fn fill(&mut self, out: &mut [u32]) {
        let left = (CORE_WORDS - self.used).min(out.len());
        out[..left].copy_from_slice(&self.last[self.used..self.used + left]);
        self.used += left;
        let mut k = left;
        while out.len() - k >= CORE_WORDS {
            let dst: &mut [u32; CORE_WORDS] = (&mut out[k..k + CORE_WORDS])
                .try_into()
                .expect("a whole chunk");
            Words::generate(&self.key, &mut self.pos, dst);
            k += CORE_WORDS;
        }
        if k < out.len() {
            Words::generate(&self.key, &mut self.pos, &mut self.last);
            let m = out.len() - k;
            out[k..].copy_from_slice(&self.last[..m]);
            self.used = m;
        }
    }
}

/// A filter's random stream (module docs).
#[derive(Clone)]
pub(crate) struct Stream {
    rng: Words,
    buf: Box<[u32; BLOCK]>,
    pos: usize,
    zig: &'static Zig,
}

impl std::fmt::Debug for Stream {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Stream").field("pos", &self.pos).finish()
    }
}

impl Stream {
    /// The stream of a seed (from `field::seed::stream_seed`).
    pub fn new(seed: [u8; 32]) -> Stream {
        Stream {
            rng: Words::new(seed),
            buf: Box::new([0; BLOCK]),
            pos: BLOCK,
            zig: zig(),
        }
    }

    #[cold]
    #[inline(never)]
    fn refill(&mut self) {
        self.rng.fill(&mut self.buf[..]);
        self.pos = 0;
    }

    /// The next 32-bit word.
    #[inline(always)]
    fn word32(&mut self) -> u32 {
        if self.pos >= BLOCK {
            self.refill();
        }
        let w = self.buf[self.pos];
        self.pos += 1;
        w
    }

    /// The next 64-bit word: two 32-bit words, the first one low.
    #[inline(always)]
    pub fn word(&mut self) -> u64 {
        let lo = self.word32() as u64;
        let hi = self.word32() as u64;
        lo | hi << 32
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        let lo = self.word32();
        let hi = self.word32();
        uniform_of(lo, hi)
    }

    /// The words of the buffer not used yet (refilled first when none is left; at least
    /// one), for a caller that draws a run of values from them itself and then marks
    /// what it used with [`Stream::consume`]: the values are the ones [`Stream::uniform`]
    /// would have drawn ([`uniform_of`] on the words `2i`, `2i + 1`), and words it leaves
    /// unused stay for the next draws.
    #[inline]
    pub fn pending(&mut self) -> &[u32] {
        if self.pos >= BLOCK {
            self.refill();
        }
        &self.buf[self.pos..]
    }

    /// Marks the first `k` words of [`Stream::pending`] used.
    #[inline]
    pub fn consume(&mut self, k: usize) {
        debug_assert!(self.pos + k <= BLOCK);
        self.pos = (self.pos + k).min(BLOCK);
    }

    /// A word straight from the generator, past the buffer: the rare paths of the
    /// Ziggurat draw theirs so, which leaves the buffer to the run being filled.
    #[inline]
    fn fresh(&mut self) -> u64 {
        self.rng.next_u64()
    }

    /// Uniform integer in `lo..hi` (`lo < hi`), without bias (Lemire's multiply-and-reject).
    pub fn range(&mut self, lo: usize, hi: usize) -> usize {
        debug_assert!(lo < hi);
        let n = (hi - lo) as u64;
        // reject the low products that would over-represent some values
        let zone = n.wrapping_neg() % n;
        loop {
            let m = self.word() as u128 * n as u128;
            if (m as u64) >= zone {
                return lo + (m >> 64) as usize;
            }
        }
    }

    /// One standard normal draw.
    #[inline(always)]
    pub fn normal(&mut self) -> f64 {
        let bits = self.word32();
        let (i, u) = layer_and_u(bits);
        let x = u * self.zig.x[i];
        if x.abs() < self.zig.x[i + 1] {
            x
        } else {
            self.normal_slow(i, u, x)
        }
    }

    /// The wedge and tail tests of a try that missed the rectangle, and further tries, on
    /// words from [`Stream::fresh`].
    #[cold]
    #[inline(never)]
    fn normal_slow(&mut self, mut i: usize, mut u: f64, mut x: f64) -> f64 {
        let z = self.zig;
        // uniform in (0, 1), 52 random bits, never 0 (for logarithms); in [0, 1), 53 bits
        let open01 =
            |w: u64| f64::from_bits((w >> 12) | 0x3ff0_0000_0000_0000) - (1.0 - f64::EPSILON / 2.0);
        let unit = |w: u64| (w >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        loop {
            if i == 0 {
                // the tail beyond R
                loop {
                    let a = libm::log(open01(self.fresh())) / ZIG_R;
                    let b = libm::log(open01(self.fresh()));
                    if -2.0 * b >= a * a {
                        return if u < 0.0 { a - ZIG_R } else { ZIG_R - a };
                    }
                }
            }
            if z.f[i + 1] + (z.f[i] - z.f[i + 1]) * unit(self.fresh())
                < crate::fastmath::exp_neg_half_bits(x * x)
            {
                return x;
            }
            (i, u) = layer_and_u(self.rng.next_u32());
            x = u * z.x[i];
            if x.abs() < z.x[i + 1] {
                return x;
            }
        }
    }

    /// Fills `out` with standard normal draws, the Ziggurat on whole runs of the buffer:
    /// a branch-free pass tries one word per output (the rectangle test, 98.8 % accepted)
    /// and notes where it missed; then each output whose try missed runs the wedge and
    /// tail tests and its further tries on fresh words ([`Stream::normal_slow`]). Each
    /// output is the Ziggurat's result on its own words, so the draws are as exact and as
    /// independent as [`Stream::normal`]'s; only the order in which words are used
    /// differs.
    pub fn fill_normal(&mut self, out: &mut [f64]) {
        let zig = self.zig;
        let mut missed = [0u64; BLOCK / 64];
        let mut done = 0;
        while done < out.len() {
            if self.pos >= BLOCK {
                self.refill();
            }
            let take = (BLOCK - self.pos).min(out.len() - done);
            let first = self.pos;
            self.pos += take;
            let words = &self.buf[first..first + take];
            let dst = &mut out[done..done + take];
            let flags = &mut missed[..take.div_ceil(64)];
            let any = rectangle_tries(zig, words, dst, flags);
            if any {
                // one flag bit per try (about one try in 80 misses), visited in ascending
                // order (the fresh words go to the misses in output order)
                for (base, &flags) in (0..).step_by(64).zip(&missed[..take.div_ceil(64)]) {
                    let mut word = flags;
                    while word != 0 {
                        let k = base + word.trailing_zeros() as usize;
                        let (i, u) = layer_and_u(self.buf[first + k]);
                        out[done + k] = self.normal_slow(i, u, out[done + k]);
                        word &= word - 1;
                    }
                }
            }
            done += take;
        }
    }
}

/// The uniform [`Stream::uniform`] makes of the words `lo` and `hi` (the 64-bit word
/// `lo | hi << 32`): in `[0, 1)`, 53 random bits.
#[inline(always)]
pub(crate) fn uniform_of(lo: u32, hi: u32) -> f64 {
    ((lo as u64 | (hi as u64) << 32) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The layer `i` (low 8 bits) and the uniform `u ∈ [−1, 1)` (high 24 bits, as a float in
/// `[2, 4)` minus 3: `k·2⁻²³ − 1`) of one try.
#[inline(always)]
fn layer_and_u(bits: u32) -> (usize, f64) {
    let i = (bits & 0xff) as usize;
    let u = f64::from_bits(((bits >> 8) as u64) << 28 | 0x4000_0000_0000_0000) - 3.0;
    (i, u)
}

/// The first try of the Ziggurat for each word: `dst[k] = u·Xᵢ` from `words[k]`, and bit
/// `k mod 64` of `missed[k / 64]` set where the try fell outside its layer's rectangle
/// (to be redone), else clear; true when any try missed. With AVX2 four tries at a time
/// in vector registers ([`rectangle_tries_avx2`]), else [`rectangle_tries_portable`]:
/// the same multiplication and comparison, so the same values and flags.
#[inline]
fn rectangle_tries(zig: &Zig, words: &[u32], dst: &mut [f64], missed: &mut [u64]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if crate::fastmath::widest_level() >= crate::fastmath::Level::V3
        && let Some(simd) = pulp::x86::V3::try_new()
    {
        return simd.vectorize(
            #[inline(always)]
            || rectangle_tries_avx2(simd, zig, words, dst, missed),
        );
    }
    rectangle_tries_portable(zig, words, dst, missed)
}

/// [`rectangle_tries`] one try at a time (the reference the vector form is tested on,
/// and the path without AVX2).
#[inline(always)]
fn rectangle_tries_portable(zig: &Zig, words: &[u32], dst: &mut [f64], missed: &mut [u64]) -> bool {
    let n = dst.len();
    let (words, missed) = (&words[..n], &mut missed[..n.div_ceil(64)]);
    missed.fill(0);
    let mut any = 0u64;
    for k in 0..n {
        let (i, u) = layer_and_u(words[k]);
        let x = u * zig.x[i];
        dst[k] = x;
        let m = u64::from(crate::fastmath::not_below(x.abs(), zig.x[i + 1]));
        missed[k / 64] |= m << (k % 64);
        any |= m;
    }
    any != 0
}

/// [`rectangle_tries`] with AVX2, four tries per step: `u` built in the vector registers
/// from the words' high 24 bits ([`layer_and_u`]'s bit pattern), each layer's `(Xᵢ,
/// Xᵢ₊₁)` read as one 16-byte pair ([`Zig::pairs`]) and the four pairs regrouped into
/// the four `Xᵢ` and the four `Xᵢ₊₁` by two unpacks (the compiler's own vector form read
/// the two tables one `f64` at a time, eight loads and six shuffles per four tries),
/// the comparison's four flags taken with one mask move. The tail (fewer than four)
/// runs as the portable form.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn rectangle_tries_avx2(
    simd: pulp::x86::V3,
    zig: &Zig,
    words: &[u32],
    dst: &mut [f64],
    missed: &mut [u64],
) -> bool {
    use core::arch::x86_64::{__m128d, __m128i, __m256d, _CMP_NLT_UQ};
    let n = dst.len();
    let (words, missed) = (&words[..n], &mut missed[..n.div_ceil(64)]);
    missed.fill(0);
    let (avx, avx2, sse2) = (simd.avx, simd.avx2, simd.sse2);
    let two = avx._mm256_set1_epi64x(0x4000_0000_0000_0000);
    let three = avx._mm256_set1_pd(3.0);
    let abs = avx._mm256_castsi256_pd(avx._mm256_set1_epi64x(0x7fff_ffff_ffff_ffff));
    let mut any = 0u64;
    let whole = n - n % 4;
    let (wq, _) = words[..whole].as_chunks::<4>();
    let (dq, _) = dst[..whole].as_chunks_mut::<4>();
    // sixteen steps of four tries fill one flag word, kept in a register meanwhile
    for (flags, (wg, dg)) in missed.iter_mut().zip(wq.chunks(16).zip(dq.chunks_mut(16))) {
        let mut bits = 0u64;
        for (j, (w4, d4)) in wg.iter().zip(dg.iter_mut()).enumerate() {
            // u = f64::from_bits((bits >> 8) << 28 | 2.0's bits) − 3 (layer_and_u)
            let wv: __m128i = pulp::cast(*w4);
            let wide = avx2._mm256_cvtepu32_epi64(sse2._mm_srli_epi32::<8>(wv));
            let ub = avx2._mm256_or_si256(avx2._mm256_slli_epi64::<28>(wide), two);
            let u = avx._mm256_sub_pd(avx._mm256_castsi256_pd(ub), three);
            let pair = |k: usize| -> __m128d { pulp::cast(zig.pairs[(w4[k] & 0xff) as usize]) };
            let lo = |k: usize| avx._mm256_castpd128_pd256(pair(k));
            let a = avx._mm256_insertf128_pd::<1>(lo(0), pair(2));
            let b = avx._mm256_insertf128_pd::<1>(lo(1), pair(3));
            let xi = avx._mm256_unpacklo_pd(a, b);
            let next = avx._mm256_unpackhi_pd(a, b);
            let x = avx._mm256_mul_pd(u, xi);
            *d4 = pulp::cast::<__m256d, [f64; 4]>(x);
            let miss = avx._mm256_cmp_pd::<_CMP_NLT_UQ>(avx._mm256_and_pd(x, abs), next);
            bits |= (avx._mm256_movemask_pd(miss) as u64) << (4 * j);
        }
        *flags = bits;
        any |= bits;
    }
    for k in whole..n {
        let (i, u) = layer_and_u(words[k]);
        let x = u * zig.x[i];
        dst[k] = x;
        let m = u64::from(crate::fastmath::not_below(x.abs(), zig.x[i + 1]));
        missed[k / 64] |= m << (k % 64);
        any |= m;
    }
    any != 0
}

#[cfg(test)]
mod tests {
    //! The generator must be the standard normal (moments, tail, a χ² test on bins), its
    //! tables must be Doornik's, and the stream must be reproducible.
    use super::*;

    /// The stream's words are `ChaCha8Rng`'s, whatever the mix of word reads, pairs and
    /// buffer fills (of any length, whole core outputs or not) the stream makes.
    #[test]
    fn keystream_chunks_are_chacha8rng_s_on_every_instruction_set() {
        use rand::{Rng, SeedableRng};
        let seed: [u8; 32] = std::array::from_fn(|i| (i * 59 + 3) as u8);
        let key = Words::new(seed).key;
        for level in crate::fastmath::levels() {
            crate::fastmath::WIDEST.with(|w| w.set(level));
            // from the start, across the carry into the counter's high word, at its end
            for pos in [0, 8, 1000, (1 << 32) - 3, u64::MAX - 2] {
                let mut want = rand_chacha::ChaCha8Rng::from_seed(seed);
                want.set_word_pos(16 * pos as u128);
                let mut got = [0u32; CORE_WORDS];
                chacha8_chunk(&key, pos, &mut got);
                let want: Vec<u32> = (0..CORE_WORDS).map(|_| want.next_u32()).collect();
                assert_eq!(got[..], want[..], "{level:?}, block {pos}");
            }
        }
        crate::fastmath::WIDEST.with(|w| w.set(crate::fastmath::Level::V4));
    }

    #[test]
    fn words_are_chacha8rng_s_word_for_word() {
        for level in crate::fastmath::levels() {
            crate::fastmath::WIDEST.with(|w| w.set(level));
            words_are_chacha8rng_s(level);
        }
        crate::fastmath::WIDEST.with(|w| w.set(crate::fastmath::Level::V4));
    }

    fn words_are_chacha8rng_s(level: crate::fastmath::Level) {
        use rand::{Rng, SeedableRng};
        for seed in [
            [0u8; 32],
            [7u8; 32],
            std::array::from_fn(|i| (i * 37) as u8),
        ] {
            let mut want = rand_chacha::ChaCha8Rng::from_seed(seed);
            let mut got = Words::new(seed);
            let mut x = 0x2545_f491_4f6c_dd1du64;
            for _ in 0..4000 {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                match x % 7 {
                    0..=2 => {
                        let n = [0, 1, 63, 64, 65, 128, BLOCK, 700][(x >> 8) as usize % 8];
                        let mut a = vec![0u32; n];
                        let mut b = vec![0u8; 4 * n];
                        got.fill(&mut a);
                        want.fill_bytes(&mut b);
                        let b: Vec<u32> = b
                            .chunks_exact(4)
                            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
                            .collect();
                        assert_eq!(a, b, "{level:?}");
                    }
                    3..=4 => assert_eq!(got.next_u32(), want.next_u32(), "{level:?}"),
                    _ => assert_eq!(got.next_u64(), want.next_u64(), "{level:?}"),
                }
            }
        }
    }

    #[test]
    fn ziggurat_tables_are_doornik_s_256_layers() {
        let z = zig();
        // rand_distr's published table (generated independently), a few entries
        assert!((z.x[0] - 3.910_757_959_537_09).abs() < 1e-12, "{}", z.x[0]);
        assert!((z.x[2] - 3.449_278_298_560_964).abs() < 1e-12, "{}", z.x[2]);
        assert!(
            (z.x[128] - 1.535_342_571_438_843).abs() < 1e-12,
            "{}",
            z.x[128]
        );
        assert!(
            (z.x[255] - 0.215_241_895_913_273_8).abs() < 1e-12,
            "{}",
            z.x[255]
        );
        assert!(z.x.windows(2).all(|w| w[0] > w[1]));
        // the top layer closes the ziggurat: its area x[255]·(1 − f[255]) is V
        let top = z.x[255] * (1.0 - z.f[255]);
        assert!((top - ZIG_V).abs() < 1e-9, "top layer area {top}");
    }

    #[test]
    fn normal_draws_have_the_standard_normal_s_moments_and_bins() {
        let mut s = Stream::new([7; 32]);
        let n = 2_000_000;
        let mut v = vec![0.0; n];
        s.fill_normal(&mut v);
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64;
        let kurt = v.iter().map(|x| x.powi(4)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 4.0 / (n as f64).sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 0.004, "variance {var}");
        assert!((kurt - 3.0).abs() < 0.03, "fourth moment {kurt}");
        // χ² over 40 bins of width 0.2 on [−4, 4) and two tails: expected counts from erf
        let cdf = |x: f64| 0.5 * (1.0 + libm::erf(x / std::f64::consts::SQRT_2));
        let mut count = [0usize; 42];
        for &x in &v {
            let k = if x < -4.0 {
                0
            } else if x >= 4.0 {
                41
            } else {
                (1 + ((x + 4.0) / 0.2) as usize).min(40)
            };
            count[k] += 1;
        }
        let mut chi2 = 0.0;
        for (k, &c) in count.iter().enumerate() {
            let (lo, hi) = match k {
                0 => (f64::NEG_INFINITY, -4.0),
                41 => (4.0, f64::INFINITY),
                _ => (-4.0 + 0.2 * (k - 1) as f64, -4.0 + 0.2 * k as f64),
            };
            let p = cdf(hi) - cdf(lo);
            let e = p * n as f64;
            chi2 += (c as f64 - e) * (c as f64 - e) / e;
        }
        // 41 degrees of freedom: the 99.9 % quantile is 74.7
        assert!(chi2 < 74.7, "χ² {chi2}");
        // the tail beyond R is reached, with about its probability (2·(1 − Φ(R)) ≈ 2.6e-4)
        let tail = v.iter().filter(|x| x.abs() > ZIG_R).count() as f64 / n as f64;
        assert!((tail - 2.58e-4).abs() < 0.4e-4, "tail share {tail}");
    }

    #[test]
    fn vector_rectangle_tries_are_the_portable_ones() {
        // every length up to a block and a half's worth of flag words, on generator words
        // and on words built to hit every layer's edges (u = ±1 and near 0)
        let z = zig();
        let mut s = Stream::new([9; 32]);
        let mut words: Vec<u32> = (0..BLOCK).map(|_| s.word32()).collect();
        for (k, w) in words.iter_mut().enumerate().take(3 * 256) {
            let hi = [0u32, 0x00ff_ffff, 0x0080_0000, 0x007f_ffff][k / 256 % 4];
            *w = hi << 8 | (k % 256) as u32;
        }
        for n in (0..=BLOCK).filter(|n| n % 7 == 0 || *n < 70 || n % 64 < 5) {
            let (mut d0, mut d1) = (vec![0.0; n], vec![1.0; n]);
            let (mut m0, mut m1) = ([0u64; BLOCK / 64], [u64::MAX; BLOCK / 64]);
            let k = n.div_ceil(64);
            let a0 = rectangle_tries_portable(z, &words[..n], &mut d0, &mut m0[..k]);
            let a1 = rectangle_tries(z, &words[..n], &mut d1, &mut m1[..k]);
            assert_eq!(a0, a1, "n = {n}");
            assert_eq!(m0[..k], m1[..k], "n = {n}");
            assert!(
                d0.iter().zip(&d1).all(|(a, b)| a.to_bits() == b.to_bits()),
                "n = {n}"
            );
            // the flags are the misses of Stream::normal's rectangle test
            for (i, &w) in words[..n].iter().enumerate() {
                let (l, u) = layer_and_u(w);
                let miss = crate::fastmath::not_below((u * z.x[l]).abs(), z.x[l + 1]);
                assert_eq!(m0[i / 64] >> (i % 64) & 1 == 1, miss, "n = {n}, try {i}");
            }
            words.rotate_left(13);
        }
    }

    #[test]
    fn uniforms_drawn_from_the_pending_words_are_the_stream_s() {
        let (mut a, mut b) = (Stream::new([5; 32]), Stream::new([5; 32]));
        let mut k = 0;
        while k < 5000 {
            // runs of every length, some ending on an odd word (the next uniform then
            // straddles a refill, drawn by `uniform`)
            let words = a.pending();
            let run = (k % 37).min(words.len() / 2);
            let got: Vec<u64> = (0..run)
                .map(|i| uniform_of(words[2 * i], words[2 * i + 1]).to_bits())
                .collect();
            a.consume(2 * run);
            for g in got {
                assert_eq!(g, b.uniform().to_bits(), "draw {k}");
                k += 1;
            }
            assert_eq!(a.uniform().to_bits(), b.uniform().to_bits(), "draw {k}");
            if k % 3 == 0 {
                assert_eq!(a.normal().to_bits(), b.normal().to_bits());
            }
            k += 1;
        }
    }

    #[test]
    fn same_seed_same_draws_and_ranges_stay_in_range() {
        let (mut a, mut b) = (Stream::new([3; 32]), Stream::new([3; 32]));
        for k in 0..3000 {
            match k % 4 {
                0 => assert_eq!(a.normal().to_bits(), b.normal().to_bits()),
                1 => assert_eq!(a.uniform().to_bits(), b.uniform().to_bits()),
                2 => {
                    let r = a.range(3, 10);
                    assert_eq!(r, b.range(3, 10));
                    assert!((3..10).contains(&r));
                }
                _ => {
                    let (mut x, mut y) = ([0.0; 5], [0.0; 5]);
                    a.fill_normal(&mut x);
                    b.fill_normal(&mut y);
                    assert_eq!(x.map(f64::to_bits), y.map(f64::to_bits));
                }
            }
        }
        let u: Vec<f64> = (0..10_000).map(|_| a.uniform()).collect();
        assert!(u.iter().all(|&x| (0.0..1.0).contains(&x)));
        let m = u.iter().sum::<f64>() / u.len() as f64;
        assert!((m - 0.5).abs() < 0.02);
        let mut hist = [0usize; 7];
        for _ in 0..70_000 {
            hist[a.range(0, 7)] += 1;
        }
        assert!(
            hist.iter().all(|&h| (9_400..10_600).contains(&h)),
            "{hist:?}"
        );
    }
}
