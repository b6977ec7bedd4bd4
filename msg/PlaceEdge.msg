# An undirected edge of the topological map: the robot moved between two places.
int32 a                         # the smaller place id
int32 b                         # the larger place id
int32 traversals                # how often the robot moved between a and b (either direction)
