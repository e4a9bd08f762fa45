# One corridor of the roadmap, between two locations.

string a
string b
float64 length   # metres
string density   # clear | sparse | dense
