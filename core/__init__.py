"""rockcd's Python core: samples, scenes, runs, measurements, sweeps, reports."""
