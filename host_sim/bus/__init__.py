"""The plant against the firmware process over CAN: the protocol on the Python side
(protocol, fastcodec), the bus (channel), the firmware child process (firmware), the
plant's node and its two loops (node, lockstep, realtime) with the plant's real-time
settings (rt_settings), what a run measured (hil_result) and its files (hil_output), the
bus recorder and its logs (recorder, canrec, logs), and run_hil, which puts them together
(hil).
"""
