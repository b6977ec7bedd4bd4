# A place with its similarity to a query image.
int32 place                     # place id
float64 similarity              # C(query, representative of place), 0..1
int32 num_inliers               # matches surviving GTM and the panoramic verification
float64 relative_heading        # rad in (-pi, pi]: heading of the query relative to the place's
                                # representative (positive: turned left); NaN when unknown
