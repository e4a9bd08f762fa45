# One location of the roadmap.

string id
float64 x        # in the Context's frame
float64 y
string area      # public | semi-private | private
