"""Analysis of final organoid shapes (plain numpy / scipy over the public CSR arrays).

Modules (import the one you need; this package imports nothing heavy):

* ``shape``    -- per-cell geometry: face areas and centroids, cell height, truncated-cone
  curvature, side anisometry, midplane reduced volume, thickness modulation, h(c) fit,
  and :func:`shape.observe`, the whole per-shape record.
* ``neighbours`` -- cell adjacency graph, topological distances, pair correlations
  g_gamma(d), polygon-class counts, topological charge.
* ``theory``   -- theory lines of MODEL.md "Theory lines" (flat epithelium h0, A0, w0;
  reduced-volume line; c0, k_c, k_G; slope line of h(c)).
* ``overlap``  -- self-overlap detection of final shapes.
* ``classify`` -- morphology labels and the features behind them.
* ``growth``   -- v(N_c) of growing runs from their traces (Fig. 4a).
* ``runs``     -- analysis of run files into /analysis, and the labels.
"""
