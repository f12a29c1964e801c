"""Campaigns: sweep specs and their expansion, the plan and its cost model, the execution
backends, the results directory (manifest, claims, catalog), refinement and progress.
A campaign runs :func:`organoid_cli.simulate.simulate` and stores each run with
:mod:`organoid_cli.store`; the catalog reads what :mod:`organoid_cli.analysis` wrote."""
