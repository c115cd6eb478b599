//! A fixed-capacity ring buffer that hands out its contents as (at most two) chronological
//! slices, so plots can draw straight from it without copying a point per frame.

/// The newest `capacity` values pushed, oldest first.
#[derive(Debug, Clone)]
pub struct Ring<T> {
    buf: Vec<T>,
    capacity: usize,
    /// Index of the oldest value once the buffer is full (the next one to be overwritten).
    head: usize,
}

impl<T: Copy> Ring<T> {
    /// An empty ring keeping at most `capacity` (≥ 1) values.
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Ring {
            buf: Vec::with_capacity(capacity),
            capacity,
            head: 0,
        }
    }

    /// Append a value, dropping the oldest when full.
    pub fn push(&mut self, value: T) {
        if self.buf.len() < self.capacity {
            self.buf.push(value);
        } else {
            self.buf[self.head] = value;
            self.head = (self.head + 1) % self.capacity;
        }
    }

    /// Number of values held.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// True when nothing has been pushed since the last clear.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// Most values the ring keeps.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Forget every value (keeps the allocation).
    pub fn clear(&mut self) {
        self.buf.clear();
        self.head = 0;
    }

    /// The contents, oldest first, as two slices (the second may be empty).
    pub fn as_slices(&self) -> (&[T], &[T]) {
        let (newer, older) = self.buf.split_at(self.head);
        (older, newer)
    }

    /// The newest value.
    pub fn last(&self) -> Option<&T> {
        if self.buf.is_empty() {
            None
        } else {
            Some(&self.buf[(self.head + self.buf.len() - 1) % self.buf.len()])
        }
    }

    /// Values oldest first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &T> {
        let (a, b) = self.as_slices();
        a.iter().chain(b.iter())
    }

    /// The chronological range `from..to` (indices counted from the oldest) as up to two
    /// slices.
    pub fn range(&self, from: usize, to: usize) -> (&[T], &[T]) {
        let (a, b) = self.as_slices();
        let to = to.min(a.len() + b.len());
        let from = from.min(to);
        if to <= a.len() {
            (&a[from..to], &[])
        } else if from >= a.len() {
            (&b[from - a.len()..to - a.len()], &[])
        } else {
            (&a[from..], &b[..to - a.len()])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_newest_in_order() {
        let mut r = Ring::new(4);
        for i in 0..10 {
            r.push(i);
            let all: Vec<i32> = r.iter().copied().collect();
            let expect: Vec<i32> = ((i - 3).max(0)..=i).collect();
            assert_eq!(all, expect);
            assert_eq!(r.last(), Some(&i));
        }
        let (a, b) = r.range(1, 3);
        let got: Vec<i32> = a.iter().chain(b).copied().collect();
        assert_eq!(got, vec![7, 8]);
        r.clear();
        assert!(r.is_empty() && r.last().is_none());
    }
}
