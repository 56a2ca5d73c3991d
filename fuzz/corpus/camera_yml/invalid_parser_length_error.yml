 d:f
 :