// placeholder: written by the regime helper
