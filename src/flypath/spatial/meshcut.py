r"""Cutting grown obstacles out of a navigation mesh: a repair round without a new mesh.

``flyable``'s repair rounds grow a few obstacles (or add a few *bumps*) and search again. From
:data:`~flypath.spatial.navmesh.MESH_POLYGONS` polygons on, each round used to triangulate the
whole city again (0.26 s of a 2 km city's 0.49 s per round, 10 s at 8 km). Growing only ever
takes space away: the new search polygons contain the old ones (an offset grows with its
distance; a bump is a new disc), so the new free space is the old one less the grown polygons.
:func:`cut` makes that mesh from the old one:

1. the triangles that meet a grown polygon (found through the mesh's own grid of triangles,
   then shapely's exact ``intersects``: touching counts) are taken out: the *hole*;
2. the hole's boundary edges and the grown polygons' edges, cut where they cross (GEOS's
   noding, as :meth:`NavMesh.build` does), are triangulated by Triangle; of its faces (triangles
   joined across edges that are no constraint) those inside the hole and outside every grown
   polygon are kept;
3. the new triangles are joined to each other and, edge by edge, to the triangles around the
   hole (the hole's boundary is kept vertex for vertex: every edge to a triangle outside must be
   found again, else :func:`cut` returns ``None`` and the caller builds the mesh afresh);
4. corners and pinches are found again, and the grid of triangles is patched (dead triangles
   dropped, new ones added in the same cells) rather than rebuilt.

The result is a triangulation of the same free space as :meth:`NavMesh.build` would make of the
grown polygons, so Polyanya gives the same shortest lengths (tested against fresh builds; the
polylines agree up to ties). Landmarks stay valid: a landmark's distances in the old free space
are lower bounds of those in the smaller one, and the bound of
:meth:`~flypath.spatial.navmesh.NavMesh.polyline` is the triangle inequality in the old free
space (vertices new in the cut have no distances and bound nothing).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely
from numpy.typing import NDArray

from flypath.spatial import grid as _grid
from flypath.spatial import visibility as _vis
from flypath.spatial.index import GridIndex, box_cells
from flypath.spatial.navmesh import NavMesh, _corners, _faces, _noded

__all__ = ["cut"]

Float = NDArray[np.float64]
Int = NDArray[np.int64]


def _hole(mesh: NavMesh, grown: shapely.Geometry, boxes: Float) -> Int:
    """The triangles that meet ``grown`` (closed: touching counts), sorted; ``boxes``: the
    boxes of its parts."""
    cand = np.unique(np.concatenate(
        [mesh.index.query_box(*b) for b in boxes] or [np.zeros(0, dtype=np.int64)]))
    if not cand.shape[0]:
        return cand
    return cand[shapely.intersects(grown, shapely.polygons(mesh.verts[mesh.tri[cand]]))]


def _in_triangles(pts: Float, corners: Float) -> NDArray[np.bool_]:
    """Per point ``(k, 2)``: strictly inside one of the anticlockwise triangles ``(h, 3, 2)``
    (a face's point is never on an edge of the hole's triangles: it is a triangle's centroid,
    and the hole's edges are constraints)."""
    a, b, c = corners[:, 0][None], corners[:, 1][None], corners[:, 2][None]
    p = pts[:, None, :]

    def side(u: Float, v: Float) -> Float:
        return (v[..., 0] - u[..., 0]) * (p[..., 1] - u[..., 1]) \
            - (v[..., 1] - u[..., 1]) * (p[..., 0] - u[..., 0])

    inside = (side(a, b) > 0) & (side(b, c) > 0) & (side(c, a) > 0)
    return np.asarray(inside.any(axis=1), dtype=bool)


def _patched_index(index: GridIndex, new_id: Int, boxes: Float) -> GridIndex:
    """``index`` (a grid of the mesh's triangles) with each old id ``i`` renumbered
    ``new_id[i]`` (dropped where -1) and ``boxes`` ``(k, 4)`` added as the ids after the kept
    ones, in the same cells (as :meth:`GridIndex.from_boxes` would place them)."""
    gidx, geo = index.gidx, index.geo
    nx, ny, n, total = int(gidx[0]), int(gidx[1]), int(gidx[2]), int(gidx[4])
    s_off = _grid.HEADER  # the layout of flypath.spatial.grid
    i_off = s_off + nx * ny + 1
    start = gidx[s_off: i_off]
    items = gidx[i_off: i_off + total]
    first = gidx[i_off + total: i_off + total + 2 * n].reshape(-1, 2)
    cells = np.repeat(np.arange(nx * ny, dtype=np.int64), np.diff(start))
    renum = new_id[items]
    alive = renum >= 0
    cells, renum = cells[alive], renum[alive]
    kept = int((new_id >= 0).sum())
    ix0, ix1, iy0, iy1 = box_cells(boxes, geo, nx, ny)
    w = ix1 - ix0 + 1
    counts = w * (iy1 - iy0 + 1)
    owner = np.repeat(np.arange(boxes.shape[0], dtype=np.int64), counts)
    k = np.arange(int(counts.sum()), dtype=np.int64) - np.repeat(np.cumsum(counts) - counts,
                                                                   counts)
    add_cells = (iy0[owner] + k // w[owner]) * nx + ix0[owner] + k % w[owner]
    order = np.argsort(add_cells, kind="stable")
    add_cells, add_items = add_cells[order], owner[order] + kept
    at = np.searchsorted(cells, add_cells, side="right")
    cells = np.insert(cells, at, add_cells)
    items = np.insert(renum, at, add_items)
    new_start = np.zeros(nx * ny + 1, dtype=np.int64)
    np.cumsum(np.bincount(cells, minlength=nx * ny), out=new_start[1:])
    new_first = np.zeros((kept + boxes.shape[0], 2), dtype=np.int64)
    old = np.flatnonzero(new_id >= 0)
    new_first[new_id[old]] = first[old]
    new_first[kept:] = np.column_stack([ix0, iy0])
    m = kept + boxes.shape[0]
    out = np.concatenate([np.array([nx, ny, m, m, items.shape[0]], dtype=np.int64), new_start,
                          items, new_first.reshape(-1)]).astype(np.int64)
    return GridIndex(geo.copy(), out)


def _pslg(mesh: NavMesh, ht: Int, b0: Int, b1: Int, pg: _vis.Polygons, owners: Int
          ) -> tuple[Float, Int, Int, Int]:
    """The plane graph to triangulate: the hole's boundary edges ``b0 -> b1`` (global vertex
    ids) and the grown polygons' rings, noded where they cross (as the build does). Returns its
    vertices (sorted), segments, the vertices' owners, and the hole's vertex ids ``hv``."""
    rs = pg.ring_start
    sizes = np.diff(rs)
    ring = np.repeat(np.arange(sizes.shape[0]), sizes)
    kk = np.arange(pg.verts.shape[0])
    nxt = np.where(kk == rs[1:][ring] - 1, rs[:-1][ring], kk + 1)
    poly_of = np.repeat(np.arange(len(pg)), np.diff(pg.poly_ring))[ring]
    hv = np.unique(ht.reshape(-1))
    pts = np.ascontiguousarray(np.vstack([mesh.verts[hv], pg.verts]))
    own = np.concatenate([mesh.owner[hv], owners[poly_of]]).astype(np.int64)
    local = np.searchsorted(hv, np.stack([b0, b1], axis=1))
    segs = np.vstack([local, hv.shape[0] + np.column_stack([kk, nxt])]).astype(np.int64)
    uniq_c, inv = np.unique(pts.view(np.complex128).reshape(-1), return_inverse=True)
    uniq = np.ascontiguousarray(uniq_c.view(np.float64).reshape(-1, 2))
    inv = inv.reshape(-1)
    none = np.iinfo(np.int64).max
    owner_u = np.full(uniq.shape[0], none, dtype=np.int64)
    np.minimum.at(owner_u, inv, np.where(own < 0, none, own))  # the lowest polygon owns it
    owner_u[owner_u == none] = -1
    segs = np.sort(inv[segs], axis=1)
    segs = np.unique(segs[segs[:, 0] != segs[:, 1]], axis=0)
    uniq, segs, owner_u = _noded(uniq, segs, owner_u, np.ones(segs.shape[0], dtype=bool))
    return uniq, segs, owner_u, hv


def _free_faces(uniq: Float, segs: Int, hole_corners: Float, grown: shapely.Geometry
                ) -> tuple[Float, Int, Int, NDArray[np.bool_]]:
    """Triangle's triangulation of the plane graph: vertices, triangles (anticlockwise), their
    neighbours (-1: none) and which are free (their face, triangles joined across edges that
    are no constraint, has the centroid of its largest triangle in the hole, whose triangles'
    corners are ``hole_corners`` ``(h, 3, 2)``, and in no grown polygon)."""
    import triangle  # noqa: PLC0415 - a dependency; imported by the mesh's build already

    out = triangle.triangulate({"vertices": uniq, "segments": segs}, "pQn")
    lv = np.ascontiguousarray(out["vertices"], dtype=float)
    lt = np.ascontiguousarray(out["triangles"], dtype=np.int64)
    la = np.ascontiguousarray(np.asarray(out["neighbors"], dtype=np.int64)[:, [2, 0, 1]])
    a, b, c = lv[lt[:, 0]], lv[lt[:, 1]], lv[lt[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    cw = cross < 0
    lt[cw] = lt[cw][:, [0, 2, 1]]
    la[cw] = la[cw][:, [2, 1, 0]]
    nl = np.int64(lv.shape[0] + 1)
    out_segs = np.sort(np.asarray(out["segments"], dtype=np.int64), axis=1)
    e0 = np.minimum(lt, lt[:, [1, 2, 0]])
    e1 = np.maximum(lt, lt[:, [1, 2, 0]])
    face, first = _faces(la, np.isin(e0 * nl + e1, out_segs[:, 0] * nl + out_segs[:, 1]))
    big = np.full(first.shape[0], -1, dtype=np.int64)
    order = np.lexsort((np.abs(cross), face))
    big[face[order]] = order  # the last (largest) of each face wins
    cen = lv[lt[big]].mean(axis=1)
    free = _in_triangles(cen, hole_corners) & ~shapely.intersects_xy(grown, cen[:, 0], cen[:, 1])
    return lv, lt, la, free[face]


def _fill(mesh: NavMesh, hole: Int, grown: shapely.Geometry, pg: _vis.Polygons,
          owners: Int) -> tuple[Float, Int, Int, Int, Int] | None:
    """Triangulate the hole less the grown polygons. Returns the vertices after the cut
    (old ones first), the new vertices' owners, the new triangles ``(k, 3)`` (global vertex
    ids, anticlockwise), their adjacency ``(k, 3)`` among themselves (-1: none), and per new
    triangle edge the old triangle across it (-1: none); ``None`` where the hole's boundary
    did not come back edge for edge."""
    tri, adj, verts = mesh.tri, mesh.adj, mesh.verts
    in_hole = np.zeros(tri.shape[0] + 1, dtype=bool)
    in_hole[hole] = True
    ht = tri[hole]
    ha = adj[hole]
    bt, bk = np.nonzero(~in_hole[ha])  # the hole's boundary edges (the last slot: -1)
    b0, b1 = ht[bt, bk], ht[bt, (bk + 1) % 3]
    outside = ha[bt, bk]
    uniq, segs, owner_u, hv = _pslg(mesh, ht, b0, b1, pg, owners)
    lv, lt, la, keep = _free_faces(uniq, segs, verts[ht], grown)
    # local vertices -> global ids: the hole's own vertices by position, the rest appended
    lc = lv.view(np.complex128).reshape(-1)
    hc = np.ascontiguousarray(verts[hv]).view(np.complex128).reshape(-1)
    order_h = np.argsort(hc)
    at = np.clip(np.searchsorted(hc[order_h], lc), 0, hc.shape[0] - 1)
    known = hc[order_h][at] == lc
    used = np.zeros(lv.shape[0], dtype=bool)
    used[lt[keep].reshape(-1)] = True
    fresh = used & ~known
    gid = np.where(known, hv[order_h][at], -1)
    gid[fresh] = verts.shape[0] + np.arange(int(fresh.sum()))
    lown = np.concatenate([owner_u, np.full(lv.shape[0] - owner_u.shape[0], -1)])
    new_verts = np.vstack([verts, lv[fresh]])
    keep_id = np.full(lt.shape[0] + 1, -1, dtype=np.int64)
    keep_id[:-1][keep] = np.arange(int(keep.sum()))
    nt = gid[lt[keep]]
    na = keep_id[la[keep]]
    # edges to the triangles around the hole, found again by their two vertices
    big_n = np.int64(new_verts.shape[0] + 1)
    nkey = np.minimum(nt, nt[:, [1, 2, 0]]) * big_n + np.maximum(nt, nt[:, [1, 2, 0]])
    border = outside >= 0
    bkey = (np.minimum(b0, b1) * big_n + np.maximum(b0, b1))[border]
    bout = outside[border]
    so = np.argsort(bkey)
    bkey, bout = bkey[so], bout[so]
    if not bkey.shape[0]:
        return new_verts, lown[fresh].astype(np.int64), nt, na, np.full(na.shape, -1)
    pos = np.clip(np.searchsorted(bkey, nkey), 0, bkey.shape[0] - 1)
    hit = (na < 0) & (bkey[pos] == nkey)
    if int(hit.sum()) != bkey.shape[0] or np.unique(nkey[hit]).shape[0] != bkey.shape[0]:
        return None  # the hole's boundary did not come back edge for edge
    return new_verts, lown[fresh].astype(np.int64), nt, na, np.where(hit, bout[pos], -1)


def cut(mesh: NavMesh, polys: _vis.Polygons, owners: Int) -> NavMesh | None:
    """``mesh`` less the polygons ``polys`` (``owners``: the polygon number each stands for in
    the mesh's ``owner``; see the module docstring). ``None`` where the cut could not keep
    the boundary of what it re-triangulated (the caller builds a mesh afresh)."""
    pg = _vis.as_polygons(polys)
    if not len(pg):
        return mesh
    grown = shapely.union_all(pg.geoms())
    shapely.prepare(grown)
    hole = _hole(mesh, grown, pg.boxes)
    if not hole.shape[0]:
        return mesh
    filled = _fill(mesh, hole, grown, pg, np.asarray(owners, dtype=np.int64))
    if filled is None:
        return None
    verts, owner_new, nt, na, across = filled
    t = mesh.tri.shape[0]
    dead = np.zeros(t, dtype=bool)
    dead[hole] = True
    new_id = np.full(t + 1, -1, dtype=np.int64)
    kept = t - hole.shape[0]
    new_id[:-1][~dead] = np.arange(kept)
    tri = np.vstack([mesh.tri[~dead], nt])
    adj = new_id[mesh.adj[~dead]]
    # the old triangles' edges into the hole: to the new triangle across, found in `across`
    k_new = np.nonzero(across >= 0)
    adj[new_id[across[k_new]], _slot(mesh.tri, across[k_new], nt[k_new[0]], k_new[1])] = \
        kept + k_new[0]
    na = np.where(across >= 0, new_id[np.maximum(across, 0)], np.where(na >= 0, na + kept, -1))
    adj = np.ascontiguousarray(np.vstack([adj, na]))
    tri = np.ascontiguousarray(tri)
    corner, pinch_at, pinch_tri = _corners_after(mesh, verts, tri, adj, new_id[:-1],
                                                 np.unique(np.concatenate(
                                                     [mesh.tri[hole].reshape(-1),
                                                      nt.reshape(-1)])))
    tv = verts[nt]
    boxes = np.column_stack([tv[:, :, 0].min(1), tv[:, :, 1].min(1), tv[:, :, 0].max(1),
                             tv[:, :, 1].max(1)])
    index = _patched_index(mesh.index, new_id[:-1], boxes)
    fan = max(mesh.fan, int(np.bincount(tri.reshape(-1)).max(initial=0)) + 1)
    lm = mesh.lm
    if lm.shape[0]:
        lm = np.hstack([lm, np.full((lm.shape[0], verts.shape[0] - lm.shape[1]), np.inf)])
    return replace(mesh, verts=np.ascontiguousarray(verts), tri=tri, adj=adj, corner=corner,
                   owner=np.concatenate([mesh.owner, owner_new]).astype(np.int64),
                   pinch_at=pinch_at, pinch_tri=pinch_tri, index=index, fan=fan, lm=lm)


def _corners_after(mesh: NavMesh, verts: Float, tri: Int, adj: Int, new_id: Int,
                   affected: Int) -> tuple[NDArray[np.bool_], Int, Int]:
    """:func:`~flypath.spatial.navmesh._corners` of the cut mesh, found again only for the
    ``affected`` vertices (those of the hole's and the new triangles: every other vertex has
    the same triangles around it, renumbered by ``new_id``)."""
    nv = verts.shape[0]
    mark = np.zeros(nv, dtype=bool)
    mark[affected] = True
    sub = np.flatnonzero(mark[tri].any(axis=1))  # every triangle around an affected vertex
    c_sub, pa_sub, pt_sub = _corners(verts, tri[sub], adj[sub])
    corner = np.concatenate([mesh.corner, np.zeros(nv - mesh.corner.shape[0], dtype=bool)])
    corner[affected] = c_sub[affected]
    old_v = np.repeat(np.arange(mesh.pinch_at.shape[0] - 1, dtype=np.int64),
                      np.diff(mesh.pinch_at))
    stay = ~mark[old_v]
    new_v = np.repeat(np.arange(nv, dtype=np.int64), np.diff(pa_sub))
    take = mark[new_v]
    pv = np.concatenate([old_v[stay], new_v[take]])
    pt = np.concatenate([new_id[mesh.pinch_tri[stay]], sub[pt_sub[take]]])
    order = np.argsort(pv, kind="stable")
    pinch_at = np.zeros(nv + 1, dtype=np.int64)
    np.cumsum(np.bincount(pv, minlength=nv), out=pinch_at[1:])
    return corner, pinch_at, np.ascontiguousarray(pt[order]).astype(np.int64)


def _slot(tri: Int, t: Int, nt: Int, k: Int) -> Int:
    """Per pair: the edge slot of old triangle ``t`` that is edge ``k`` of new triangle ``nt``
    (the same two vertices, the other way round)."""
    a = nt[np.arange(k.shape[0]), k]
    rows = tri[t]
    # old edge j runs rows[j] -> rows[j + 1]; across from new edge a -> b it runs b -> a
    return np.argmax(rows[:, [1, 2, 0]] == a[:, None], axis=1).astype(np.int64)
