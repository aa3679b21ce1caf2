// The GPU raycaster's walk (included by raycast.comp, after the segment handlers it calls: segConstant,
// segCorners, segLeaf, leafCell): a uniform DDA per level on a small stack over the flat tree, skipping
// what include/brume/traverse/hdda.h skips.
const int kUpper = 0, kLower = 1, kLeaf = 2, kVirtual = 3;
struct Frame {
    vec3 origin;  // of the grid walked
    float size;   // of its children, in cells
    int n;        // children per axis
    int kind;
    uint node;    // the upper or lower node, or the leaf
    float tile;   // kVirtual: the tile's value, and its high corner
    vec3 tileHi;
    ivec3 idx, stp;
    vec3 tNext;
    float t, tb;
    bool done;    // its last child has been handed out
};
Frame stack[4];
int sp = -1;

bool clipBox(vec3 lo, vec3 hi, inout float ta, inout float tb)
{
    for (int a = 0; a < 3; ++a) {
        if (rd[a] == 0.0) {
            if (!(ro[a] >= lo[a] && ro[a] < hi[a])) return false;
            continue;
        }
        float t0 = (lo[a] - ro[a]) / rd[a], t1 = (hi[a] - ro[a]) / rd[a];
        ta = max(ta, min(t0, t1));
        tb = min(tb, max(t0, t1));
    }
    return ta < tb;
}

void push(int kind, vec3 origin, float size, int n, uint node, float tile, vec3 tileHi, float ta, float tb)
{
    ++sp;
    stack[sp].origin = origin;
    stack[sp].size = size;
    stack[sp].n = n;
    stack[sp].kind = kind;
    stack[sp].node = node;
    stack[sp].tile = tile;
    stack[sp].tileHi = tileHi;
    stack[sp].t = ta;
    stack[sp].tb = tb;
    stack[sp].done = false;
    for (int a = 0; a < 3; ++a) {
        float rel = (ro[a] + ta * rd[a] - origin[a]) / size;
        float i = rd[a] < 0.0 ? ceil(rel) - 1.0 : floor(rel);
        if (!(i >= 0.0)) i = 0.0;  // also catches NaN
        i = min(i, float(n - 1));
        stack[sp].idx[a] = int(i);
        if (rd[a] > 0.0) {
            stack[sp].stp[a] = 1;
            stack[sp].tNext[a] = (origin[a] + (i + 1.0) * size - ro[a]) / rd[a];
        } else if (rd[a] < 0.0) {
            stack[sp].stp[a] = -1;
            stack[sp].tNext[a] = (origin[a] + i * size - ro[a]) / rd[a];
        } else {
            stack[sp].stp[a] = 0;
            stack[sp].tNext[a] = kInf;
        }
    }
}

// An internal node's content box (cells with density, with the halo when trilinear), as the CPU clips to.
#ifdef TRILINEAR
const int kHalo = 1;
#else
const int kHalo = 0;
#endif

// A slot at `level` (3, 2, 1: its span 4096, 128, 8) over [t0, t1]; descends by pushing a frame.
bool slot(int level, uint child, float tile, Range range, vec3 so, float t0, float t1)
{
    if (range.hi <= 0.0) return true;
#ifdef PROJECTION
    // A node that cannot raise the maximum (lower the minimum) found so far is passed over whole.
    if (anyData && (blendMode == 0 ? range.hi <= best : blendMode == 1 ? range.lo >= best : false)) return true;
#endif
    if (range.lo == range.hi) return segConstant(t0, t1, range.lo);
    float span = level == 3 ? 4096.0 : level == 2 ? 128.0 : 8.0;
    if (child == BRUME_NO_CHILD) {
        push(kVirtual, so, level == 3 ? 128.0 : level == 2 ? 8.0 : 1.0, level == 3 ? 32 : level == 2 ? 16 : 8, 0u, tile,
             so + span, t0, t1);
        return true;
    }
    if (level == 1) return segLeaf(t0, t1, child, ivec3(so));
    float ta = t0, tb = t1;
    uint w = level == 3 ? upperWord(child) : lowerWord(child);
    vec3 lo = vec3(nodeContent(w, false, kHalo == 1)), hi = vec3(nodeContent(w, true, kHalo == 1));
    if (clipBox(lo, hi, ta, tb)) {
        if (level == 3) push(kUpper, so, 128.0, 32, w, 0.0, vec3(0.0), ta, tb);
        else push(kLower, so, 8.0, 16, w, 0.0, vec3(0.0), ta, tb);
    }
    return true;
}

// Child i of the frame on top of the stack over [t0, t1].
bool child(ivec3 i, float t0, float t1)
{
    int kind = stack[sp].kind;
    uint node = stack[sp].node;
    vec3 so = stack[sp].origin + vec3(i) * stack[sp].size;
    // An internal node's frame holds its first word.
    if (kind == kUpper) {
        int s = (i.x << 10) | (i.y << 5) | i.z;
        return slot(2, nodeChild(node, BRUME_UPPER_SLOTS, s), nodeTile(node, BRUME_UPPER_SLOTS, s),
                    nodeRange(node, BRUME_UPPER_SLOTS, s, kHalo == 1), so, t0, t1);
    }
    if (kind == kLower) {
        int s = (i.x << 8) | (i.y << 4) | i.z;
        return slot(1, nodeChild(node, BRUME_LOWER_SLOTS, s), nodeTile(node, BRUME_LOWER_SLOTS, s),
                    nodeRange(node, BRUME_LOWER_SLOTS, s, kHalo == 1), so, t0, t1);
    }
#if !defined(MARCH)
    if (kind == kLeaf) return leafCell(node, ivec3(stack[sp].origin), i, t0, t1);
#endif
    // kVirtual: a tile whose halo reaches into its +side neighbours (trilinear only). Children inside it,
    // away from its +faces, hold its value; those on a +face are bounded by the neighbours' ranges and
    // descended to cells, whose corners outside the tile are read from the tree.
    float value = stack[sp].tile, size = stack[sp].size;
    vec3 hiCorner = stack[sp].tileHi;
    bvec3 onFace = equal(so + size, hiCorner);
    if (!any(onFace)) return value > 0.0 ? segConstant(t0, t1, value) : true;
    if (size > 1.0) {
        int level = size == 128.0 ? 2 : 1;
        Range h = Range(value, value);
        for (int d = 1; d < 8; ++d) {
            ivec3 dd = ivec3((d >> 2) & 1, (d >> 1) & 1, d & 1);
            if ((dd.x == 1 && !onFace.x) || (dd.y == 1 && !onFace.y) || (dd.z == 1 && !onFace.z)) continue;
            Range nr = plainAt(level, ivec3(so) + dd * int(size));
            h.lo = min(h.lo, nr.lo);
            h.hi = max(h.hi, nr.hi);
        }
        if (h.hi <= 0.0) return true;
        if (h.lo == h.hi) return segConstant(t0, t1, h.lo);
        push(kVirtual, so, size == 128.0 ? 8.0 : 1.0, size == 128.0 ? 16 : 8, 0u, value, hiCorner, t0, t1);
        return true;
    }
    float c[8];
    ivec3 ijk = ivec3(so);
    for (int k = 0; k < 8; ++k) {
        ivec3 q = ijk + ivec3(k >> 2, (k >> 1) & 1, k & 1);
        c[k] = all(lessThan(vec3(q), hiCorner)) ? value : valueAt(q);
    }
    return segCorners(t0, t1, ijk, c);
}

// Walks every frame on the stack to its end (or until the ray is opaque). A frame whose last child has
// been handed out stays until that child's frames above it are done.
bool walkStack()
{
    for (int guard = 0; sp >= 0 && guard < 1000000; ++guard) {
        if (stack[sp].done) {
            --sp;
            continue;
        }
        vec3 tn = stack[sp].tNext;
        int a = tn.x <= tn.y ? (tn.x <= tn.z ? 0 : 2) : (tn.y <= tn.z ? 1 : 2);
        float tb = stack[sp].tb;
        float t0 = stack[sp].t, t1 = min(tn[a], tb);
        ivec3 i = stack[sp].idx;
        if (!(tn[a] < tb)) stack[sp].done = true;
        else {
            int ni = i[a] + stack[sp].stp[a];
            if (ni < 0 || ni >= stack[sp].n) stack[sp].done = true;
            else {
                stack[sp].idx[a] = ni;
                stack[sp].tNext[a] = (stack[sp].origin[a] + float(ni + (stack[sp].stp[a] > 0 ? 1 : 0)) * stack[sp].size - ro[a]) / rd[a];
            }
        }
        stack[sp].t = t1;
        if (t1 > t0 && !child(i, t0, t1)) return false;
    }
    return true;
}

// One leaf over [t0, t1): the march takes its samples from the brick directly; the closed forms walk its cells.
bool segLeaf(float t0, float t1, uint leaf, ivec3 origin)
{
#if defined(MARCH)
    ivec3 b = brickBase(leaf);
#endif
#if defined(MARCH) && defined(TRILINEAR) && defined(HARDWARE_FETCH)
    MARCH_SAMPLES(t0, t1, filtered(b, origin, ro + t * rd))
#elif defined(MARCH) && defined(TRILINEAR)
    MARCH_SAMPLES(t0, t1, lerp3From(b, origin, ro + t * rd))
#elif defined(MARCH)
    MARCH_SAMPLES(t0, t1, texelFetch(atlas, b + clamp(ivec3(floor(ro + t * rd)) - origin, 0, 7), 0).r)
#else
    // The leaf's cells: one more frame, walked by walkStack (leafCell).
    push(kLeaf, vec3(origin), 1.0, 8, leaf, 0.0, vec3(0.0), t0, t1);
    return true;
#endif
}

#if !defined(MARCH)
// Cell i of leaf `leaf` (origin o) over [t0, t1]: a voxel's value, or a dual cell from the leaf's brick.
bool leafCell(uint leaf, ivec3 o, ivec3 i, float t0, float t1)
{
    ivec3 b = brickBase(leaf);
#if defined(TRILINEAR) && defined(HARDWARE_FETCH)
    // Simpson's rule on the texture unit's filtered values (three taps per cell).
    float I = (t1 - t0) * (filtered(b, o, ro + t0 * rd) + 4.0 * filtered(b, o, ro + (0.5 * (t0 + t1)) * rd) + filtered(b, o, ro + t1 * rd)) / 6.0;
    return I > 0.0 ? addIntegral(I) : true;
#elif defined(TRILINEAR)
    float c[8];
    for (int k = 0; k < 8; ++k) c[k] = texelFetch(atlas, b + i + ivec3(k >> 2, (k >> 1) & 1, k & 1), 0).r;
    return segCorners(t0, t1, o + i, c);
#else
    float v = texelFetch(atlas, b + i, 0).r;
    return v > 0.0 ? segConstant(t0, t1, v) : true;
#endif
}
#endif

// Walks the cell-space ray ro + t rd (already set) over [0, tMax), clipped to the density's box first.
void walkRay(float tMax)
{
    // From the ray's entry into the density's box: coordinates there stay small, and so do float errors.
    float ta = 0.0, tb = tMax;
    if (tw[BRUME_HEADER_HAS_DENSITY] == 0u || !clipBox(boxLo, boxHi, ta, tb)) return;
    tBase = ta;
    ro += ta * rd;
    tb -= ta;
    // Root entries do not overlap: visit those the ray crosses in the order it enters them.
    float lastTa = -1.0;
    int lastIdx = -1;
    for (uint visited = 0u; visited < rootCount(); ++visited) {
        int best = -1;
        float bestTa = kInf, bestTb = 0.0;
        for (uint e = 0u; e < rootCount(); ++e) {
            if (rootRange(e, kHalo == 1).hi <= 0.0) continue;
            vec3 lo = vec3(rootOrigin(e));
            float a0 = 0.0, b0 = tb;
            if (!clipBox(lo, lo + 4096.0, a0, b0)) continue;
            bool after = a0 > lastTa || (a0 == lastTa && int(e) > lastIdx);
            if (after && (a0 < bestTa || (a0 == bestTa && int(e) < best))) { best = int(e); bestTa = a0; bestTb = b0; }
        }
        if (best < 0) return;
        lastTa = bestTa;
        lastIdx = best;
        uint e = uint(best);
        if (!slot(3, rootChild(e), rootTile(e), rootRange(e, kHalo == 1), vec3(rootOrigin(e)), bestTa, bestTb)) return;
        if (!walkStack()) return;
    }
}
