"""Benchmarks that print figures, never assert them: SIL, the numpy law and campaigns
(sil_bench), and real time over the CAN-socket stand-in and vcan (rtbench).
"""
