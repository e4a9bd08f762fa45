# One change in the world on the robot's old route (or a price, or the robot's start).

string KIND_DENSITY=density                    # a corridor's obstacle density changed
string KIND_CORRIDOR_REMOVED=corridor_removed  # a corridor is gone
string KIND_LENGTH=length                      # a corridor's length changed (metres)
string KIND_AREA=area                          # a location's area kind changed
string KIND_LOCATION_REMOVED=location_removed  # a location is gone (no longer free space)
string KIND_PRICE=price                        # a QA's price per unit changed
string KIND_START=start                        # the robot's start location changed

string kind
string element    # a corridor "a-b" in travel order, a location id, or a QA name
string before     # e.g. "clear", "public", "100"; empty when not applicable
string after      # e.g. "dense", "private", "500"; empty when the element is gone
string[] ends     # a corridor's two location ids (empty for other elements)
