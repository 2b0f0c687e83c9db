"""Strict schemas of every file host_sim reads: params (PARAMS.json), scenario, training."""
