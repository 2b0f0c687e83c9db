"""The paper's Section 4 reproduced and its claims judged (reproduce): `make paper`.
"""
