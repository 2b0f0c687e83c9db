"""From a plant to a controller file: the paper's training of the f network (training and
training_figures), the designer for any plant file of order 1..4 (designer), and the check
of adaptation gains too large for one period (gain_check).
"""
