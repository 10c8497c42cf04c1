"""The paper's figures drawn with matplotlib (the optional extra snailctl[plot]), from the model and the notebook."""
