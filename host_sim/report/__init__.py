"""What a closed-loop run is judged and drawn by: its figures of merit (metrics) and the
figures of runs (plots).
"""
