"""What every part of host_sim uses: output files written whole or not at all (atomic),
input files read bounded, regular files only (files), signals that end a run with a partial
result (interrupt), where things are (paths), and python-can's asammdf import deferred until
an .mf4 is needed (deferred_mf4).
"""
