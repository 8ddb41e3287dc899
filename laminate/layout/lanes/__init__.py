"""Stage 3: the ports on the free edges (fans of mouths or barbs) and the lanes the channels take to them."""
