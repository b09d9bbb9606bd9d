"""Certification of the study's plain-rule cages, in one place.

The box-centre rule closes passages narrower than a box, so some "caged" verdicts are false.
The certifier (`cagepipe.caging.certify.certify_verdict`) decides a caged verdict: proven cage,
proven escape, or undecided at the floor. Modules in pipeline order: `verdict` (one verdict's
certification, with its second pass), `samples` (the seeded samples and their chunks),
`verdicts` (the certified sample of the caged verdicts and its file), `designs` (per sampled
shape, whether a design cages it with a proven cage, and its file), `shares` (stratified shares
of each proof), `rates` (the certified rate next to the plain one; design-level rates) and
`files` (the jobs: shards in, certified chunks and tables out). They load the certifier's
kernels: nothing is re-exported from `cagepipe.study`.
"""
