//! A sparse map from the integer offsets of one octree depth to node indices: a dense table of
//! 8x8x8 blocks, each block a dense table of indices, allocated when a node in it appears.
//! Lookups are two array reads (the point queries of [`crate::PoissonSurface`] do 27 per depth).

const SHIFT: u32 = 3;
const B: u32 = 1 << SHIFT;
const MASK: u32 = B - 1;
const EMPTY: u32 = u32::MAX;

/// Offsets `[0, 2^depth)^3` to `u32` indices.
#[derive(Clone, Debug)]
pub struct SparseGrid {
    nb: u32,
    res: u32,
    table: Vec<u32>,
    blocks: Vec<[u32; (B * B * B) as usize]>,
}

impl SparseGrid {
    /// An empty map of a depth with `res` cells per axis.
    pub fn new(res: u32) -> SparseGrid {
        let nb = res.div_ceil(B);
        SparseGrid {
            nb,
            res,
            table: vec![EMPTY; (nb as usize).pow(3)],
            blocks: Vec::new(),
        }
    }

    #[inline]
    fn split(&self, o: [u32; 3]) -> (usize, usize) {
        let b = ((o[2] >> SHIFT) * self.nb + (o[1] >> SHIFT)) * self.nb + (o[0] >> SHIFT);
        let l = ((o[2] & MASK) * B + (o[1] & MASK)) * B + (o[0] & MASK);
        (b as usize, l as usize)
    }

    /// The index stored at `o` (`None` outside the cube or when absent).
    #[inline]
    pub fn get(&self, o: [i64; 3]) -> Option<u32> {
        let r = self.res as i64;
        if o.iter().any(|&c| c < 0 || c >= r) {
            return None;
        }
        self.get_u([o[0] as u32, o[1] as u32, o[2] as u32])
    }

    /// [`SparseGrid::get`] for offsets known to be inside the cube.
    #[inline]
    pub fn get_u(&self, o: [u32; 3]) -> Option<u32> {
        let (b, l) = self.split(o);
        let bi = self.table[b];
        if bi == EMPTY {
            return None;
        }
        let v = self.blocks[bi as usize][l];
        (v != EMPTY).then_some(v)
    }

    /// Stores `v` at `o` (inside the cube).
    pub fn insert(&mut self, o: [u32; 3], v: u32) {
        let (b, l) = self.split(o);
        if self.table[b] == EMPTY {
            self.table[b] = self.blocks.len() as u32;
            self.blocks.push([EMPTY; (B * B * B) as usize]);
        }
        let bi = self.table[b] as usize;
        self.blocks[bi][l] = v;
    }
}

/// Per-node values of one depth stored directly in 8x8x8 blocks (zero where a block holds no
/// node): a point query reads a coefficient with two array reads, without going through the
/// node index.
#[derive(Clone, Debug)]
pub struct BlockValues {
    nb: u32,
    table: Vec<u32>,
    blocks: Vec<[f64; (B * B * B) as usize]>,
}

impl BlockValues {
    /// The values `values[i]` at the offsets `keys[i]` of a depth with `res` cells per axis.
    pub fn new(res: u32, keys: &[[u32; 3]], values: &[f64]) -> BlockValues {
        let nb = res.div_ceil(B);
        let mut out = BlockValues {
            nb,
            table: vec![EMPTY; (nb as usize).pow(3)],
            blocks: Vec::new(),
        };
        for (k, v) in keys.iter().zip(values) {
            let (b, l) = out.split(*k);
            if out.table[b] == EMPTY {
                out.table[b] = out.blocks.len() as u32;
                out.blocks.push([0.0; (B * B * B) as usize]);
            }
            let bi = out.table[b] as usize;
            out.blocks[bi][l] = *v;
        }
        out
    }

    #[inline]
    fn split(&self, o: [u32; 3]) -> (usize, usize) {
        let b = ((o[2] >> SHIFT) * self.nb + (o[1] >> SHIFT)) * self.nb + (o[0] >> SHIFT);
        let l = ((o[2] & MASK) * B + (o[1] & MASK)) * B + (o[0] & MASK);
        (b as usize, l as usize)
    }

    /// The value at `o` (inside the cube): `None` when its block holds no node (so no node
    /// exists there), else the value (zero for an absent node of a present block).
    #[inline]
    pub fn get(&self, o: [u32; 3]) -> Option<f64> {
        let (b, l) = self.split(o);
        let bi = self.table[b];
        (bi != EMPTY).then(|| self.blocks[bi as usize][l])
    }
}
