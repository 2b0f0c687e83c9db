"""Software in the loop: the firmware's C core stepped in-process (native), PARAMS.json
(params), scenario files (scenario), the reference y_d (reference_signal), closed-loop runs
(runner), many runs stepped together (batch), and the same law written in numpy
(numpy_law), the independent implementation the tests compare against.
"""
